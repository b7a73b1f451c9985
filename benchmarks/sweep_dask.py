"""Throughput of a tdcr.sweep of batched IK: one process against a 2-worker Dask LocalCluster.

    python benchmarks/sweep_dask.py [--sets 24] [--targets 200]

Each parameter set solves one batch of pose IK targets (``Robot.inverse_kinematics`` on an
(N, 4, 4) array, parallel in Rust). Prints IK solutions per second, wall time, for: the single
process with rayon on every core; the single process with RAYON_NUM_THREADS=1 (a subprocess);
and ``tdcr.sweep`` on a ``LocalCluster(n_workers=2, threads_per_worker=1)`` whose workers run
with RAYON_NUM_THREADS=1 (one core each). The cluster's start-up is not timed; one warm-up
sweep runs on it first.
"""

import argparse
import json
import os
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


def run_serial(params) -> dict:
    t = time.perf_counter()
    ok = sum(tdcr.sweep(solve, params, progress=False))
    return {"wall_s": time.perf_counter() - t, "converged": ok}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sets", type=int, default=24)
    ap.add_argument("--targets", type=int, default=200)
    ap.add_argument("--serial-only", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    params = [(4 + s % 3, s, a.targets) for s in range(a.sets)]
    total = a.sets * a.targets
    if a.serial_only:
        print(json.dumps(run_serial(params)))
        return 0
    rows = {}
    solve(params[0])  # warm-up (imports, page faults)
    rows["one process, rayon on all cores"] = run_serial(params)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, __file__, "--serial-only", "--sets", str(a.sets), "--targets", str(a.targets)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    rows["one process, RAYON_NUM_THREADS=1"] = json.loads(out.stdout)
    from dask.distributed import Client, LocalCluster

    os.environ["RAYON_NUM_THREADS"] = "1"  # inherited by the worker processes
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1) as cluster, Client(cluster) as client:
        ex = client.get_executor()
        tdcr.sweep(solve, params[:4], executor=ex, progress=False)
        t = time.perf_counter()
        ok = sum(tdcr.sweep(solve, params, executor=ex, chunksize=2, progress=False))
        rows["Dask LocalCluster, 2 workers × 1 thread"] = {"wall_s": time.perf_counter() - t, "converged": ok}
    load = os.getloadavg()
    print(f"{a.sets} sets × {a.targets} pose targets = {total} IK solves; load average {load[0]:.1f}")
    print("| run | wall s | IK solves/s | converged |")
    print("|---|---:|---:|---:|")
    for k, v in rows.items():
        print(f"| {k} | {v['wall_s']:.2f} | {total / v['wall_s']:.0f} | {v['converged']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
