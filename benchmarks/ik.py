"""IK benchmark: success rate, iterations and time per solve on random reachable targets.

Targets are the tips of random limited configurations (each segment's curvature vector
uniform in |κ| ≤ max_curvature), so every target is reachable. For m = 2…7 segments of
ℓ = 0.2 m, R = 0.015 m, max_curvature = 10 1/m, position and pose tasks, default options
(tol = 1e-6 m / rad, max_iterations = 100, restarts = 8, seed = 0). The goal is a success
rate ≥ 99.5 %; nothing is asserted.

Time per solve is measured on single-target calls (one thread, includes the Python call);
the batch column is the wall time of one parallel batch call divided by the number of
targets.

    python benchmarks/ik.py [--targets 2000] [--m 2 3 4 5 6 7]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import tdcr


def random_configs(m: int, n: int, seed: int, k_max: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    kappa = k_max * np.sqrt(rng.random((n, m)))
    phi = rng.uniform(-math.pi, math.pi, (n, m))
    return np.stack([kappa, phi], axis=-1).reshape(n, 2 * m)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=2000)
    ap.add_argument("--m", type=int, nargs="+", default=[2, 3, 4, 5, 6, 7])
    ap.add_argument("--max-curvature", type=float, default=10.0)
    args = ap.parse_args()
    n = args.targets
    print(
        f"{n} random reachable targets per row; ℓ = 0.2 m, R = 0.015 m, "
        f"max_curvature = {args.max_curvature:g} 1/m; tol = 1e-6"
    )
    head = (
        f"{'m':>2} {'task':>8} {'success %':>10} {'median it':>10} {'p99 it':>7} "
        f"{'median µs/solve':>16} {'batch mean µs':>15}"
    )
    print(head)
    print("-" * len(head))
    for m in args.m:
        r = tdcr.Robot.uniform(m, 0.2, 0.015, max_curvature=args.max_curvature)
        q = random_configs(m, n, seed=2024 + m, k_max=args.max_curvature)
        tips = r.forward(q)[:, -1]
        for task in ("position", "pose"):
            targets = tips if task == "pose" else tips[:, :3, 3]
            times = np.empty(n)
            its = np.empty(n, dtype=np.int64)
            ok = np.empty(n, dtype=bool)
            for i in range(n):
                t0 = time.perf_counter()
                res = r.inverse_kinematics(targets[i], task=task)
                times[i] = time.perf_counter() - t0
                its[i] = res.iterations
                ok[i] = res.converged
            t0 = time.perf_counter()
            batch = r.inverse_kinematics(targets, task=task)
            t_batch = (time.perf_counter() - t0) / n
            assert np.array_equal(batch.converged, ok) and np.array_equal(batch.iterations, its)
            print(
                f"{m:>2} {task:>8} {100 * ok.mean():>10.2f} {np.median(its):>10.0f} "
                f"{np.percentile(its, 99):>7.0f} {1e6 * np.median(times):>16.1f} "
                f"{1e6 * t_batch:>15.2f}"
            )


if __name__ == "__main__":
    main()
