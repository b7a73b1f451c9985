"""Planner benchmark: success rate on generated obstacle scenes and speed, for
``method="paper"``, ``"task_priority"`` and ``"qp"`` side by side.

* **Success**: ``tdcr.scenarios.generate(seed)`` for seed = 0 … N−1 (feasible by
  construction: a reference motion keeps ≥ 8 mm of clearance while the tip-only plan
  collides). Each scene is planned with the paper's method with every interior frame as a
  characteristic point (``points = 1 … m−1``, α automatic), with the task-priority form of
  E18 on the same points, and with ``method="qp"``; a plan counts when ``Plan.success``
  (the whole motion, every sample and every substep between them, within 1 mm of the path,
  positive clearance certified over the motion, no limit hit;
  ``tests/unit/test_plan_qp.py`` re-checks the verdict independently).
* **Speed**: the Fig 6 scene (m = 6, 3 obstacles, 1,001 samples, pose task), ``"paper"`` as
  the figure defines it (characteristic point at frame 5) and ``"qp"``, in interleaved rounds;
  each time is the CPU time of the calling thread (``time.thread_time_ns``: the planner runs
  on it with the GIL released, and on a shared machine wall time would count the slices other
  processes held the core); the result is the median over rounds, and the ratio the median of
  the per-round ratios.
* **Speed, characteristic points**: the README's 4-segment scene (``Robot.uniform(4, 0.1,
  0.008, radius=0.012, max_curvature=30)``, a 5 cm move over 501 samples, a sphere beside Σ2
  and a capsule beside Σ3, ``points=[2, 3]``) at dt = 0.02, 0.01 and 0.005 s, ``"paper"``
  against ``"task_priority"`` the same way (goal: task_priority ≤ 3× paper), with the
  substeps each took (a count that does not depend on the machine's load).

* **Scene generation**: ``tdcr.scenarios.generate(seed)`` for seed = 0 … N−1, each timed by
  the process's CPU time (``time.process_time``: the generator's batches run on rayon
  workers, so the calling thread's time would miss them) and by wall time; the result is the
  median over the seeds (goal: ≤ 10 ms per scene).

    python benchmarks/planner.py [--scenes 100] [--rounds 15] [--generate 50]

``benchmarks/run.py`` imports :func:`plan_case` (its table's plan rows); :func:`speed` and
:func:`success_rate` are this script's own report.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Dict, List

from tdcr import scenarios


def speed(rounds: int = 15) -> Dict[str, float]:
    """Median CPU time (ms) of one Fig 6 plan with "paper" and with "qp", and qp / paper."""
    sc = scenarios.fig6()
    times: Dict[str, List[float]] = {"paper": [], "qp": []}
    ratios = []
    sc.run(method="qp")  # warm-up
    for r in range(rounds):
        order = ["paper", "qp"] if r % 2 == 0 else ["qp", "paper"]
        this = {}
        for method in order:
            t0 = time.thread_time_ns()
            plan = sc.run(method=method)
            this[method] = (time.thread_time_ns() - t0) * 1e-6
            if not plan.success:
                raise RuntimeError(f"fig6 with method={method!r} failed: {plan.reason}")
        for k, v in this.items():
            times[k].append(v)
        ratios.append(this["qp"] / this["paper"])
    return {
        "paper_ms": statistics.median(times["paper"]),
        "qp_ms": statistics.median(times["qp"]),
        "qp_over_paper": statistics.median(ratios),
        "samples": 1001,
        "segments": sc.robot.n_segments,
        "obstacles": len(sc.obstacles),
    }


def readme_scene():
    """The README's 4-segment scene: (robot, q0, tip path of 501 samples, [sphere, capsule]).
    The obstacles sit beside Σ2 and Σ3 where the tip-only plan passes."""
    import numpy as np

    import tdcr

    robot = tdcr.Robot.uniform(4, 0.1, 0.008, radius=0.012, max_curvature=30)
    q0 = np.array([3, 0, 3, 0, 2, 0, 2, 0.0])
    tip0 = robot.forward(q0)[-1][:3, 3]
    u = np.linspace(0.0, 1.0, 501)
    path = tip0 + (u**3 * (10 - 15 * u + 6 * u**2))[:, None] * [0.0, 0.05, 0.0]
    fr = robot.forward(tdcr.plan_dcm(robot, q0, path, dt=0.01, method="paper").q[-1])
    sphere = tdcr.Sphere(fr[2][:3, 3] - 0.016 * fr[2][:3, 0], 0.006)
    c3 = fr[3][:3, 3] + 0.014 * fr[3][:3, 0]
    capsule = tdcr.Capsule(c3, c3 + 0.03 * fr[3][:3, 0], 0.004)
    return robot, q0, path, [sphere, capsule]


POINT_METHODS = ("paper", "task_priority")


def speed_points(rounds: int = 15, dts=(0.02, 0.01, 0.005)) -> Dict[float, Dict[str, float]]:
    """Per dt: median CPU time (ms) of one README-scene plan with ``points=[2, 3]`` for
    "paper" and "task_priority", the median per-round ratio task_priority / paper, and the
    substeps of each (Plan.substeps summed)."""
    import tdcr

    robot, q0, path, obstacles = readme_scene()
    out: Dict[float, Dict[str, float]] = {}
    for dt in dts:

        def run(method: str, dt: float = dt):
            return tdcr.plan_dcm(robot, q0, path, dt=dt, obstacles=obstacles, points=[2, 3], method=method)

        times: Dict[str, List[float]] = {m: [] for m in POINT_METHODS}
        ratios = []
        substeps = {}
        for r in range(rounds):
            this = {}
            for method in POINT_METHODS if r % 2 == 0 else POINT_METHODS[::-1]:
                t0 = time.thread_time_ns()
                plan = run(method)
                this[method] = (time.thread_time_ns() - t0) * 1e-6
                if not plan.success:
                    raise RuntimeError(f"README scene, dt = {dt}, method={method!r} failed: {plan.reason}")
                substeps[method] = int(plan.substeps.sum())
            for k, v in this.items():
                times[k].append(v)
            ratios.append(this["task_priority"] / this["paper"])
        out[dt] = {
            "paper_ms": statistics.median(times["paper"]),
            "task_priority_ms": statistics.median(times["task_priority"]),
            "task_priority_over_paper": statistics.median(ratios),
            "ratio_min": min(ratios),
            "ratio_max": max(ratios),
            "paper_substeps": substeps["paper"],
            "task_priority_substeps": substeps["task_priority"],
        }
    return out


METHODS = ("paper", "qp")


def plan_case(method: str):
    """A zero-argument callable that runs one Fig 6 plan (m = 6, 3 obstacles, 1,001 samples,
    pose task) with ``method``: the workload ``benchmarks/run.py`` times in its table."""
    sc = scenarios.fig6()
    return lambda: sc.run(method=method)


def generation_speed(scenes: int = 50) -> Dict[str, float]:
    """Median CPU and wall time (ms) of ``scenarios.generate(seed)`` over seeds 0 … scenes−1,
    and the slowest CPU time (ms)."""
    scenarios.generate(0)  # warm-up (imports, caches)
    cpu: List[float] = []
    wall: List[float] = []
    for seed in range(scenes):
        c0, w0 = time.process_time(), time.perf_counter()
        scenarios.generate(seed)
        cpu.append((time.process_time() - c0) * 1e3)
        wall.append((time.perf_counter() - w0) * 1e3)
    return {
        "scenes": scenes,
        "cpu_ms": statistics.median(cpu),
        "wall_ms": statistics.median(wall),
        "max_cpu_ms": max(cpu),
    }


def success_rate(scenes: int = 100) -> Dict[str, object]:
    """Plan.success counts of "paper", "task_priority" (all interior frames as characteristic
    points) and "qp" on ``scenes`` generated scenes, with the seeds that failed."""
    counts = {"paper": 0, "task_priority": 0, "qp": 0}
    failed: Dict[str, List[int]] = {k: [] for k in counts}
    for seed in range(scenes):
        s = scenarios.generate(seed)
        points = tuple(range(1, s.robot.n_segments))
        for method in counts:
            kw = {} if method == "qp" else {"points": points}
            plan = s.run(method=method, **kw)
            if plan.success:
                counts[method] += 1
            else:
                failed[method].append(seed)
    return {"scenes": scenes, "success": counts, "failed": failed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--generate", type=int, default=50, help="scenes timed by generation_speed")
    args = ap.parse_args()
    g = generation_speed(args.generate)
    print(
        f"scenarios.generate over {g['scenes']} seeds: median {g['cpu_ms']:.1f} ms CPU, "
        f"{g['wall_ms']:.1f} ms wall (slowest {g['max_cpu_ms']:.1f} ms CPU; goal ≤ 10 ms)"
    )
    sp = speed(args.rounds)
    print(
        f"Fig 6 (m = {sp['segments']}, {sp['obstacles']} obstacles, {sp['samples']} samples), "
        f"median CPU time over {args.rounds} rounds:"
    )
    print(f"  paper {sp['paper_ms']:.2f} ms   qp {sp['qp_ms']:.2f} ms   qp/paper {sp['qp_over_paper']:.2f}")
    print(f"README scene (m = 4, 2 obstacles, 501 samples, points=[2, 3]), median CPU time over {args.rounds} rounds:")
    for dt, r in speed_points(args.rounds).items():
        print(
            f"  dt = {dt:5.3f} s  paper {r['paper_ms']:7.2f} ms ({r['paper_substeps']} substeps)   "
            f"task_priority {r['task_priority_ms']:7.2f} ms ({r['task_priority_substeps']} substeps)   "
            f"task_priority/paper {r['task_priority_over_paper']:.2f} "
            f"[{r['ratio_min']:.2f}, {r['ratio_max']:.2f}] (goal ≤ 3)"
        )
    sr = success_rate(args.scenes)
    print(f"Success on {sr['scenes']} generated scenes (Plan.success):")
    for k, v in sr["success"].items():
        print(f"  {k:14s} {v:4d} / {sr['scenes']}   failed: {sr['failed'][k][:20]}")


if __name__ == "__main__":
    main()
