"""Throughput of a tdcr.sweep: one process against a 2-worker Dask LocalCluster.

    python benchmarks/sweep_dask.py [--workload ik|plans] [--sets 24] [--targets 200] [--repeat 3]

``--workload ik`` (default): each parameter set solves one batch of pose IK targets
(``Robot.inverse_kinematics`` on an (N, 4, 4) array, parallel in Rust over every core).
``--workload plans``: each parameter set plans one generated obstacle scene
(``tdcr.scenarios.random(seed).run(method="qp")``, 1,001 samples; one plan runs on one thread).

Prints items per second (IK solutions or plans), wall time, for: the single process with
rayon on every core; the single process with RAYON_NUM_THREADS=1 (a subprocess); and
``tdcr.sweep`` on a ``LocalCluster(n_workers=2, threads_per_worker=1)`` whose workers run
with RAYON_NUM_THREADS=1 (one core each). Each time is the median of ``--repeat`` sweeps. The
cluster's start-up is not timed; one warm-up sweep runs on it first. Dask's executor submits
with ``pure=False`` here, so that repeats are recomputed rather than taken from its cache.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import tdcr


def solve(params):
    """One parameter set: (m, seed, n) → number of converged IK solutions of n pose targets."""
    m, seed, n = params
    robot = tdcr.Robot.uniform(m, 0.2, 0.015, max_curvature=10.0)
    rng = np.random.default_rng(seed)
    targets = robot.forward(tdcr.to_kappa_phi(rng.uniform(-4, 4, (n, 2 * m))))[:, -1]
    res = robot.inverse_kinematics(targets, task="pose")
    return int(np.sum(res.converged))


def plan(params):
    """One parameter set: (seed,) → 1 if the qp plan of generated scene `seed` succeeds."""
    from tdcr import scenarios

    (seed,) = params
    return int(scenarios.random(seed).run(method="qp").success)


def timed(run, repeat: int) -> dict:
    """Median wall time of `repeat` calls of run() (each returning the converged count)."""
    walls, ok = [], 0
    for _ in range(repeat):
        t = time.perf_counter()
        ok = run()
        walls.append(time.perf_counter() - t)
    return {"wall_s": statistics.median(walls), "converged": ok}


def workload(a):
    if a.workload == "plans":
        return plan, [(s,) for s in range(a.sets)], a.sets
    return solve, [(4 + s % 3, s, a.targets) for s in range(a.sets)], a.sets * a.targets


def run_serial(a) -> dict:
    func, params, _ = workload(a)
    return timed(lambda: sum(tdcr.sweep(func, params, progress=False)), a.repeat)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", type=int, default=24)
    ap.add_argument("--targets", type=int, default=200, help="IK targets per set (--workload ik)")
    ap.add_argument("--workload", choices=["ik", "plans"], default="ik")
    ap.add_argument("--repeat", type=int, default=3, help="sweeps per case; the median is reported")
    ap.add_argument("--serial-only", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    func, params, total = workload(a)
    unit = "plans" if a.workload == "plans" else "IK solves"
    if a.serial_only:
        print(json.dumps(run_serial(a)))
        return 0
    rows = {}
    func(params[0])  # warm-up (imports, page faults)
    rows["one process, rayon on all cores"] = run_serial(a)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    argv = ["--workload", a.workload, "--sets", str(a.sets), "--targets", str(a.targets), "--repeat", str(a.repeat)]
    out = subprocess.run(
        [sys.executable, __file__, "--serial-only", *argv],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    rows["one process, RAYON_NUM_THREADS=1"] = json.loads(out.stdout)
    from dask.distributed import Client, LocalCluster

    os.environ["RAYON_NUM_THREADS"] = "1"  # inherited by the worker processes
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1) as cluster, Client(cluster) as client:
        ex = client.get_executor(pure=False)
        tdcr.sweep(func, params[:4], executor=ex, progress=False)
        rows["Dask LocalCluster, 2 workers × 1 thread"] = timed(
            lambda: sum(tdcr.sweep(func, params, executor=ex, chunksize=2, progress=False)), a.repeat
        )
    load = os.getloadavg()
    what = (
        f"{a.sets} generated scenes, one qp plan each"
        if a.workload == "plans"
        else (f"{a.sets} sets × {a.targets} pose targets = {total} IK solves")
    )
    print(f"{what}; median of {a.repeat} sweeps; load average {load[0]:.1f}")
    print(f"| run | wall s | {unit}/s | converged |")
    print("|---|---:|---:|---:|")
    for k, v in rows.items():
        print(f"| {k} | {v['wall_s']:.2f} | {total / v['wall_s']:.0f} | {v['converged']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
