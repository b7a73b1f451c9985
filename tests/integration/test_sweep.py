"""tdcr.sweep on executors: serial, threads, and a real local Dask cluster."""

from __future__ import annotations

import concurrent.futures as cf
import functools

import numpy as np
import pytest

import tdcr
from tdcr._sweep import sweep


def solve(params):
    """One sweep item: IK of a reachable pose for a robot built from the parameters."""
    m, seed = params
    r = tdcr.Robot.uniform(m, 0.2, 0.015, max_curvature=10.0)
    rng = np.random.default_rng(seed)
    q = np.stack([10 * np.sqrt(rng.random(m)), rng.uniform(-3, 3, m)], axis=-1).ravel()
    return r, r.inverse_kinematics(r.forward(q)[-1], task="pose", seed=seed)


def scaled(params, factor):
    return factor * params


PARAMS = [(m, s) for m in (2, 3, 4) for s in range(4)]


def same(a, b):
    assert len(a) == len(b)
    for (ra, xa), (rb, xb) in zip(a, b):
        assert ra.segments == rb.segments
        assert np.array_equal(xa.q, xb.q) and xa.iterations == xb.iterations
        assert xa.converged == xb.converged


def test_serial_and_threads_in_order():
    serial = sweep(solve, PARAMS, progress=False)
    assert all(res.converged for _, res in serial)
    with cf.ThreadPoolExecutor(3) as ex:
        same(sweep(solve, PARAMS, executor=ex, chunksize=5, progress=True), serial)
    assert sweep(functools.partial(scaled, factor=2), range(5), progress=False) == [0, 2, 4, 6, 8]
    with pytest.raises(ValueError, match="chunksize"):
        sweep(solve, PARAMS, chunksize=0)


def test_exceptions_propagate():
    with cf.ThreadPoolExecutor(2) as ex:
        with pytest.raises(ZeroDivisionError):
            sweep(lambda x: 1 / x, [1, 0, 2], executor=ex, progress=False)


def test_dask_local_cluster_equals_serial():
    distributed = pytest.importorskip("dask.distributed")
    serial = sweep(solve, PARAMS, progress=False)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            out = sweep(solve, PARAMS, executor=client.get_executor(), chunksize=2)
            same(out, serial)
            out1 = sweep(solve, PARAMS, executor=client.get_executor(), chunksize=1, progress=False)
            same(out1, serial)
