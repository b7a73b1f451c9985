"""MuJoCo equilibrium benchmark: the solve times that unit tests check only as work counts.

* **Small cases**: ``tdcr.mujoco.compare(robot, tensions=...)`` for m = 1, 2, 3 segments of
  10 disks (seeded tensions in [0, 2] N), wall time of the whole call, median over
  ``--repeat`` runs (goal: well under 0.5 s each).
* **Warm-started 6 segments**: ``MujocoChain.solve(tensions=...)`` on a 6-segment chain of
  10 disks per segment under slowly changing tensions (steps of 0.05 N), warm-started from the
  previous solve; the median of the solves' own ``solve_time`` (goal: 20 ms).

The work they do (Newton's method from the tdcr prediction, no damped simulation, a handful of
force evaluations) is asserted in tests/integration/test_mujoco.py. Nothing is asserted here.

    python benchmarks/mujoco_solve.py [--repeat 5] [--solves 20]
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Dict

import numpy as np

import tdcr
from tdcr.mujoco import MujocoChain, compare


def small_cases(repeat: int = 5) -> Dict[int, float]:
    """Median wall time (ms) of one ``compare`` per segment count."""
    out = {}
    for m in (1, 2, 3):
        robot = tdcr.Robot.uniform(m, 0.2, 0.01, disks=10)
        tensions = np.random.default_rng(m).uniform(0, 2, robot.n_tendons)
        compare(robot, tensions=tensions)  # warm-up (model compilation caches)
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            rep = compare(robot, tensions=tensions)
            times.append((time.perf_counter() - t0) * 1e3)
            if not rep.converged:
                raise RuntimeError(f"m = {m}: {rep.reason}")
        out[m] = statistics.median(times)
    return out


def warm_started(solves: int = 20) -> Dict[str, float]:
    """Median and largest solve_time (ms) of warm-started 6-segment solves."""
    robot = tdcr.Robot.uniform(6, 0.2, 0.01, disks=10)
    chain = MujocoChain(robot)
    rng = np.random.default_rng(6)
    tensions = rng.uniform(0, 2, robot.n_tendons)
    chain.solve(tensions=tensions)
    times = []
    for _ in range(solves):
        tensions = np.clip(tensions + 0.05 * rng.standard_normal(tensions.shape), 0, None)
        res, _ = chain.solve(tensions=tensions)
        if not res.converged:
            raise RuntimeError(res.reason)
        times.append(res.solve_time * 1e3)
    return {"median_ms": statistics.median(times), "max_ms": max(times), "solves": solves}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--solves", type=int, default=20)
    args = ap.parse_args()
    for m, ms in small_cases(args.repeat).items():
        print(f"compare, m = {m}: median {ms:.1f} ms over {args.repeat} runs (goal ≪ 500 ms)")
    w = warm_started(args.solves)
    print(
        f"warm-started 6-segment solve: median {w['median_ms']:.1f} ms, max {w['max_ms']:.1f} ms "
        f"over {w['solves']} solves (goal 20 ms)"
    )


if __name__ == "__main__":
    main()
