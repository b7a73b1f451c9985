"""Memory: long runs of the hot paths leave the resident set size (RSS, from
/proc/self/statm) flat.

Each test warms up first (allocator pools, rayon's thread pool, the DCM's thread-local
workspace), takes the RSS, runs the loop, collects garbage and takes it again. The bound is
5 MB of growth: a leak of one 8-byte value per call of a 10⁶-call loop would show 8 MB.
Results are discarded as the loop goes, so a leak is the only thing that can hold memory.
"""

from __future__ import annotations

import gc
import os
import time

import numpy as np
import pytest

import tdcr

BOUND = 5 * 2**20  # bytes
ROBOT = tdcr.Robot([tdcr.Segment(0.2, 0.015), tdcr.Segment(0.15, 0.012, disks=6), tdcr.Segment(0.25, 0.01)])
Q = np.array([5.0, 0.3, 2.0, -1.0, 8.0, 2.5])
V = np.array([0.01, -0.02, 0.005])

pytestmark = pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="needs /proc/self/statm (Linux)")


def rss() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def growth(loop, n: int, warmup: int) -> tuple:
    loop(warmup)
    gc.collect()
    before = rss()
    t0 = time.perf_counter()
    loop(n)
    elapsed = time.perf_counter() - t0
    gc.collect()
    return rss() - before, elapsed


def report(name, n, grown, elapsed):
    print(f"memory: {n} × {name}: RSS {grown / 2**20:+.2f} MB in {elapsed:.2f} s")
    assert grown <= BOUND, f"{name}: RSS grew by {grown / 2**20:.2f} MB over {n} calls"


@pytest.mark.parametrize("name", ["forward", "jacobian"])
def test_million_calls(name):
    f = {"forward": lambda: ROBOT.forward(Q), "jacobian": lambda: ROBOT.jacobian(Q, kind="spatial")}[name]

    def loop(n):
        for _ in range(n):
            f()

    n = 1_000_000
    grown, elapsed = growth(loop, n, 20_000)
    report(name, n, grown, elapsed)


def test_other_paths():
    """10⁵ calls of the remaining per-item functions, of the error path (a ValueError built
    and dropped per call), of list input; 10³ batch calls of 1 000 rows; 10³ IK solves."""
    qb = np.tile(Q, (1000, 1))
    bad = Q.copy()
    bad[2] = np.nan
    lengths = ROBOT.tendon_lengths(Q, "segment")
    target = ROBOT.forward(Q)[-1, :3, 3]
    as_list = Q.tolist()
    loops = {
        "tendon_lengths+configuration": (
            100_000,
            lambda: ROBOT.configuration(ROBOT.tendon_lengths(Q, "segment"), "segment"),
        ),
        "tendon_jacobian": (100_000, lambda: ROBOT.tendon_jacobian(lengths, reference="segment")),
        "list_input": (100_000, lambda: ROBOT.forward(as_list)),
        "manipulability": (100_000, lambda: tdcr.manipulability(ROBOT, Q)),
        "batch_forward": (1_000, lambda: ROBOT.forward(qb)),
        "ik": (1_000, lambda: ROBOT.inverse_kinematics(target, max_iterations=30)),
    }

    def error():
        try:
            ROBOT.forward(bad)
        except ValueError:
            pass

    loops["error_path"] = (100_000, error)
    loops["dcm_step"] = (
        100_000,
        lambda: tdcr.dcm_step(ROBOT, Q, V, points=[1], point_velocities=[[0, 0.01, 0]], damping=1e-3),
    )
    for name, (n, f) in loops.items():

        def loop(k, f=f):
            for _ in range(k):
                f()

        grown, elapsed = growth(loop, n, max(n // 50, 10))
        report(name, n, grown, elapsed)


def test_thousand_plans():
    sc = tdcr.scenarios.fig5()  # an obstacle, a characteristic point, orientation held

    def loop(n):
        for _ in range(n):
            sc.run()

    n = 1_000
    grown, elapsed = growth(loop, n, 20)
    report("plan (fig5, 1001 steps)", n, grown, elapsed)
