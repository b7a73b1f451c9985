"""Thread safety: 8 Python threads share one Robot.

* ``test_shared_robot_across_threads``: 10⁵ calls each of ``forward``, ``jacobian`` (all
  kinds, frames and arc lengths) and, when the planner is present, ``dcm_step`` — 10⁵ per
  function *in total* across the 8 threads (12 500 per thread), so that the test stays near
  a few seconds on two cores — every result identical (bit for bit) to the sequential one.
  Meanwhile a ninth thread runs the batch paths, which release the GIL and run on rayon
  (forward/jacobian of 5 000 configurations, batch IK, workspace sampling), and checks them
  against their sequential results too.
* ``test_batch_input_is_copied_before_the_gil_is_released``: a thread keeps rewriting the rows
  of an array that others pass to the batch path; every output row is the result of one
  whole input row (no torn rows: the input is copied while the GIL is held).
"""

from __future__ import annotations

import sys
import threading
import time

import numpy as np
import pytest

import tdcr

N_THREADS = 8
TOTAL_CALLS = 100_000  # per function, across all threads
ROBOT = tdcr.Robot([tdcr.Segment(0.2, 0.015), tdcr.Segment(0.15, 0.012, disks=6), tdcr.Segment(0.25, 0.01)])
M = ROBOT.n_segments


def configurations(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = np.column_stack([rng.uniform(-30, 30, (n, M)), rng.uniform(-4, 4, (n, M))])[
        :, np.argsort(np.r_[np.arange(M) * 2, np.arange(M) * 2 + 1])
    ]
    q[::7, 0::2] = 0.0  # straight segments (S1)
    q[::11, 0] = 1e-300
    return np.ascontiguousarray(q)


Q = configurations(64, 1)
V = np.array([0.01, -0.02, 0.005])


def calls():
    """The per-item work: name -> (function of index i, reference results)."""
    kinds = ("hybrid", "spatial", "body")
    points = [None, 0, 1, 2, 3]
    arcs = [0.05, 0.3, 0.59]
    out = {
        "forward": lambda i: ROBOT.forward(Q[i % len(Q)]),
        "jacobian": lambda i: (
            ROBOT.jacobian(Q[i % len(Q)], points[i % 5], kind=kinds[i % 3])
            if i % 4
            else ROBOT.jacobian(Q[i % len(Q)], s=arcs[i % 3], kind=kinds[i % 3], coordinates="curvature")
        ),
    }
    out["dcm_step"] = lambda i: (
        tdcr.dcm_step(ROBOT, Q[i % len(Q)], V, damping=1e-3)
        if i % 2
        else tdcr.dcm_step(
            ROBOT, Q[i % len(Q)], V, points=[1], point_velocities=[[0, 0.01, 0]], damping=1e-3, method="task_priority"
        )
    )
    return out


def period(name: str) -> int:
    # distinct results per function (the index pattern repeats with this period)
    return {"forward": len(Q), "jacobian": len(Q) * 5 * 3 * 4, "dcm_step": len(Q) * 2}[name]


@pytest.fixture(autouse=True)
def _fast_switching():
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)  # interleave the threads as often as possible
    yield
    sys.setswitchinterval(old)


def test_shared_robot_across_threads():
    work = calls()
    reference = {name: [np.array(f(i)) for i in range(period(name))] for name, f in work.items()}
    q_batch = configurations(5000, 2)
    ref_batch_fk = ROBOT.forward(q_batch)
    ref_batch_j = ROBOT.jacobian(q_batch, kind="spatial", coordinates="curvature")
    targets = ROBOT.forward(q_batch[:64])[:, -1, :3, 3]
    ref_ik = ROBOT.inverse_kinematics(targets, max_iterations=30, restarts=1)
    ref_ws = tdcr.workspace(ROBOT, 2000, seed=3)
    per_thread = TOTAL_CALLS // N_THREADS
    errors: list = []
    counts = [0] * N_THREADS
    batch_runs = [0]
    start = threading.Barrier(N_THREADS + 1)
    done = threading.Event()

    def worker(k: int) -> None:
        try:
            start.wait()
            for n in range(per_thread):
                i = k * per_thread + n  # every thread walks a different part of the pattern
                for name, f in work.items():
                    got = f(i)
                    want = reference[name][i % period(name)]
                    if not np.array_equal(got, want):
                        errors.append((name, k, i))
                        return
                counts[k] += 1
        except BaseException as exc:
            errors.append(exc)

    def batches() -> None:
        try:
            start.wait()
            while not done.is_set() or batch_runs[0] < 2:
                assert np.array_equal(ROBOT.forward(q_batch), ref_batch_fk)
                assert np.array_equal(ROBOT.jacobian(q_batch, kind="spatial", coordinates="curvature"), ref_batch_j)
                res = ROBOT.inverse_kinematics(targets, max_iterations=30, restarts=1)
                assert np.array_equal(res.q, ref_ik.q) and np.array_equal(res.converged, ref_ik.converged)
                assert np.array_equal(tdcr.workspace(ROBOT, 2000, seed=3).points, ref_ws.points)
                batch_runs[0] += 1
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(N_THREADS)]
    batch_thread = threading.Thread(target=batches)
    t0 = time.perf_counter()
    for t in threads + [batch_thread]:
        t.start()
    for t in threads:
        t.join(timeout=120)
    done.set()
    batch_thread.join(timeout=120)
    elapsed = time.perf_counter() - t0
    assert not any(t.is_alive() for t in threads + [batch_thread]), "a thread hung"
    assert not errors, errors[:3]
    assert sum(counts) == per_thread * N_THREADS == TOTAL_CALLS
    assert batch_runs[0] >= 2
    print(
        f"threads: {TOTAL_CALLS} calls each of {sorted(work)} on {N_THREADS} threads and "
        f"{batch_runs[0]} rounds of batch calls in {elapsed:.2f} s"
    )


def test_batch_input_is_copied_before_the_gil_is_released():
    qa, qb = Q[3].copy(), Q[4].copy()
    fa, fb = ROBOT.forward(qa), ROBOT.forward(qb)
    shared = np.tile(qa, (2000, 1))
    stop = threading.Event()
    errors: list = []

    def writer() -> None:
        rng = np.random.default_rng(0)
        while not stop.is_set():
            i = int(rng.integers(len(shared)))
            shared[i] = qb if shared[i, 0] == qa[0] else qa  # whole rows, under the GIL

    def reader() -> None:
        try:
            for _ in range(40):
                out = ROBOT.forward(shared)
                is_a = np.all(out == fa, axis=(1, 2, 3))
                is_b = np.all(out == fb, axis=(1, 2, 3))
                if not np.all(is_a | is_b):
                    errors.append("torn row")
                    return
        except BaseException as exc:
            errors.append(exc)

    w = threading.Thread(target=writer)
    readers = [threading.Thread(target=reader) for _ in range(4)]
    w.start()
    for r in readers:
        r.start()
    for r in readers:
        r.join(timeout=60)
    stop.set()
    w.join(timeout=10)
    assert not errors, errors[:3]


def test_plans_in_threads_equal_sequential():
    """The planner releases the GIL: plans made concurrently equal the sequential plan."""
    sc = tdcr.scenarios.fig5()
    want = sc.run()
    out: list = []

    def run() -> None:
        out.append(sc.run())

    threads = [threading.Thread(target=run) for _ in range(N_THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert len(out) == N_THREADS
    for p in out:
        assert np.array_equal(p.q, want.q) and np.array_equal(p.clearance, want.clearance)
