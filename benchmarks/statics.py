"""Statics benchmark: time per `Robot.statics` solve from Python, and the ratio to MuJoCo.

Robots of m = 2 and 6 segments (ℓ = 0.1 m, R = 0.01 m, three tendons each), 10 disks per
segment, EI = 0.01 N·m², disk mass 1 g, the robot mounted horizontally (gravity
(−9.81, 0, 0) m/s² in the base frame: upright, the 0.6 m six-segment chain buckles under its
own weight, q·ℓ³ > 7.84 EI), a tip force (0.02, −0.01, 0) N, tensions 0.3/0/0.1 N per segment. Each call starts from the
constant-curvature prediction (no warm start). Reports the median over repeated calls and,
in the same run, the median of ``tdcr.mujoco.solve_equilibrium`` on the ``to_mjcf`` model
with the same gravity and tensions, started from the same prediction
(``solve_equilibrium`` balances actuator, passive and bias forces only, so the MuJoCo solve
has no tip force; its time is a lower bound for the loaded case). Nothing is asserted.

    python benchmarks/statics.py [--repeat 2000]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import tdcr


def robot(m: int) -> tdcr.Robot:
    return tdcr.Robot([tdcr.Segment(0.1, 0.01, tendon_angles=[0.0, 2.1, 4.2]) for _ in range(m)],
                      convention="torsion_free")


def median_time(fn, repeat: int) -> float:
    fn()  # warm up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2000)
    args = ap.parse_args()
    gravity = np.array([-9.81, 0.0, 0.0])
    force = np.array([0.02, -0.01, 0.0])
    print(f"{'robot':<10}{'statics µs':>12}{'iters':>7}{'MuJoCo µs':>12}{'ratio':>9}")
    for m in (2, 6):
        r = robot(m)
        t = np.tile([0.3, 0.0, 0.1], m)
        res = r.statics(t, disks_per_segment=10, gravity=gravity, tip_force=force)
        assert res.converged, res.reason
        ours = median_time(lambda: r.statics(t, disks_per_segment=10, gravity=gravity,
                                              tip_force=force), args.repeat)
        mj_time = float("nan")
        note = ""
        try:
            import mujoco
            from tdcr.mujoco import MujocoChain, solve_equilibrium
            from tdcr.mujoco.report import _predict

            chain = MujocoChain(r, 10)
            chain.model.opt.gravity[:] = gravity
            chain.data.ctrl[:] = t
            start = chain.qpos_from_q(_predict(r, t, {"bending_stiffness": chain.bending_stiffness}))

            status = []

            def mj() -> None:
                out = solve_equilibrium(chain.model, chain.data, start)
                status.append(out.converged)

            mj_time = median_time(mj, max(5, args.repeat // 200))
            note = "" if all(status) else "  (MuJoCo did not converge)"
            del mujoco
        except ImportError:
            pass
        print(f"{f'{m} x 10':<10}{ours * 1e6:>12.1f}{res.iterations:>7}{mj_time * 1e6:>12.0f}"
              f"{mj_time / ours:>9.0f}{note}")


if __name__ == "__main__":
    main()
