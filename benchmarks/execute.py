"""Execution benchmark: `tdcr.mujoco.execute` speed and the Fig 5 plan's deviations.

Part 1 (always): a robot of m = 3 segments × 10 disks (ℓ = 0.1 m, R = 0.008 m, outer radius
0.01 m, EI = 0.01 N·m², 2 g disks, gravity (0, 0, −9.81) m/s²) follows a 1 s plan (the tip
moves 3 cm, quintic time law, 101 samples) in both actuation modes at the chosen timestep.
Reports the real-time factor (simulated time / stepping-loop wall time) and the share of the
loop's wall time spent outside MuJoCo: the loop time minus the time of the same number of
steps by one ``mujoco.mj_step(model, data, nstep)`` call from the same start (plain MuJoCo,
no Python per step), over the loop time; the fastest of ``--repeat`` interleaved runs of each.
Goal: ≤ 10 %.

Part 2 (``--fig5``): the Fig 5 plan (``tdcr.scenarios.fig5()``: five 0.2 m segments, 10 s,
1001 samples, a sphere beside segment 2) on a disk chain of 5 disks per segment (a coarser
chain than the default 10, to keep the 10 s run short), EI = 0.1 N·m² (the 1 m arm of the
default 0.01 N·m² buckles upright under its own weight, q·ℓ³ > 7.84·EI, and under 15 tendons'
pretension), 1 g disks, pretension 0.1 N, in both modes, with (0, 0, −9.81) m/s² and without
gravity: max and final tip deviation, smallest clearance, the verdict and the wall time.
Nothing is asserted.

    python benchmarks/execute.py [--fig5] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import tdcr
from tdcr.mujoco import execute


def _robot() -> tdcr.Robot:
    return tdcr.Robot([tdcr.Segment(0.1, 0.008, disks=10, radius=0.01) for _ in range(3)])


def _plan(robot: tdcr.Robot) -> tdcr.Plan:
    q0 = np.array([3.0, 0.0, 3.0, 1.0, 3.0, 2.0])
    tip0 = robot.forward(q0)[-1, :3, 3]
    s = np.linspace(0.0, 1.0, 101)
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    return tdcr.plan_dcm(robot, q0, tip0 + np.outer(s, [0.02, 0.02, -0.01]), dt=0.01)


def _plain_step_time(report) -> float:
    """Wall time of the report's number of steps by one mj_step(nstep) call (constant ctrl)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(report.xml)
    data = mujoco.MjData(model)
    data.qpos[:] = report.initial_qpos
    data.ctrl[:] = report.ctrl[0]
    t0 = time.perf_counter()
    mujoco.mj_step(model, data, nstep=len(report.ctrl))
    return time.perf_counter() - t0


def speed(repeat: int) -> None:
    robot = _robot()
    plan = _plan(robot)
    print(f"m = 3 × 10 disks, {len(plan.t)} samples over {plan.t[-1]:.2f} s, gravity on")
    print(
        f"{'mode':8} {'timestep (s)':>13} {'steps':>7} {'loop (s)':>9} {'plain (s)':>10} {'RTF':>6} {'outside':>8} "
        f"{'wall (s)':>9}"
    )
    for mode in ("length", "tension"):
        loop, plain, wall = [], [], []
        for _ in range(repeat):  # interleaved; the fastest of each, on a shared machine
            r = execute(plan, actuation=mode, gravity=[0, 0, -9.81], disk_mass=2e-3, settle=0.0)
            loop.append(r.loop_time)
            wall.append(r.wall_time)
            plain.append(_plain_step_time(r))
        best_loop, best_plain = min(loop), min(plain)
        share = (best_loop - best_plain) / best_loop
        rtf = len(r.ctrl) * r.timestep / best_loop
        print(
            f"{mode:8} {r.timestep:13.3e} {len(r.ctrl):7d} {best_loop:9.3f} {best_plain:10.3f} "
            f"{rtf:6.3f} {100 * share:7.1f}% {min(wall):9.3f}"
        )


def fig5() -> None:
    plan = tdcr.scenarios.fig5().run()
    print(f"\nFig 5 plan: {plan.robot.n_segments} segments, {len(plan.t)} samples, plan: {plan.reason}")
    head = f"{'mode':8} {'gravity':8} {'max dev (mm)':>12} {'final (mm)':>10} {'min cl (mm)':>11} {'wall (s)':>8}"
    print(head + "  verdict")
    for mode in ("length", "tension"):
        for g in ([0.0, 0.0, -9.81], None):
            r = execute(
                plan,
                actuation=mode,
                gravity=g,
                disks_per_segment=5,
                bending_stiffness=0.1,
                disk_mass=1e-3,
                pretension=0.1,
                settle=0.5,
            )
            print(
                f"{mode:8} {'on' if g else 'off':8} {1e3 * r.max_tip_deviation:12.3f} "
                f"{1e3 * r.final_tip_deviation:10.3f} {1e3 * np.nanmin(r.clearance):11.2f} {r.wall_time:8.1f}  "
                f"{r.reason}",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fig5", action="store_true", help="also run the Fig 5 plan in both modes")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    speed(args.repeat)
    if args.fig5:
        fig5()


if __name__ == "__main__":
    main()
