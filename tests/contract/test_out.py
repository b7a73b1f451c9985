"""``out=`` of Robot.forward and Robot.jacobian: the result is written into the caller's array,
bit-for-bit the allocating call's, and bad arrays are refused naming ``out``."""

from __future__ import annotations

import numpy as np
import pytest

import tdcr

from _fuzz_util import raises_naming

ROBOT = tdcr.Robot.uniform(4, 0.2, 0.015)
RNG = np.random.default_rng(7)


def configs(n=None):
    shape = (8,) if n is None else (n, 8)
    q = np.empty(shape)
    q[..., 0::2] = RNG.uniform(-5, 5, shape[:-1] + (4,))
    q[..., 1::2] = RNG.uniform(-np.pi, np.pi, shape[:-1] + (4,))
    return q


CALLS = {
    "forward": (lambda q, **kw: ROBOT.forward(q, **kw), (5, 4, 4)),
    "jacobian": (lambda q, **kw: ROBOT.jacobian(q, **kw), (6, 8)),
    "jacobian_body_s": (lambda q, **kw: ROBOT.jacobian(q, s=0.3, kind="body", **kw), (6, 8)),
    "jacobian_point": (lambda q, **kw: ROBOT.jacobian(q, 2, coordinates="curvature", **kw), (6, 8)),
}


@pytest.mark.parametrize("name", CALLS)
@pytest.mark.parametrize("n", [None, 0, 1, 5, 300])  # 300 rows take the rayon path
def test_out_is_written_and_returned(name, n):
    f, item = CALLS[name]
    q = configs(n)
    q0 = q.copy()
    out = np.full(item if n is None else (n, *item), np.nan)
    res = f(q, out=out)
    assert res is out
    np.testing.assert_array_equal(out, f(q))  # bit-for-bit, NaN fill overwritten everywhere
    np.testing.assert_array_equal(q, q0)
    # reused: a second call overwrites the first
    q2 = configs(n)
    f(q2, out=out)
    np.testing.assert_array_equal(out, f(q2))


def test_out_none_allocates():
    q = configs()
    np.testing.assert_array_equal(ROBOT.jacobian(q, out=None), ROBOT.jacobian(q))


def test_out_may_alias_the_input():
    """q read from inside out: the input is copied before out is written."""
    q = configs()
    ref = ROBOT.forward(q)
    buf = np.zeros(5 * 16)
    buf[3:11] = q
    res = ROBOT.forward(buf[3:11], out=buf.reshape(5, 4, 4))
    np.testing.assert_array_equal(res, ref)
    Q = configs(3)
    ref = ROBOT.jacobian(Q)
    big = np.zeros((3, 6, 8))
    big.reshape(-1)[: Q.size] = Q.reshape(-1)
    ROBOT.jacobian(big.reshape(-1)[: Q.size].reshape(3, 8), out=big)
    np.testing.assert_array_equal(big, ref)


def bad_outs():
    ro = np.empty((6, 8))
    ro.flags.writeable = False
    return [
        (np.empty((6, 7)), ValueError, "shape"),
        (np.empty((1, 6, 8)), ValueError, "shape"),
        (np.empty(48), ValueError, "shape"),
        (np.empty((6, 8), dtype=np.float32), TypeError, "float32"),
        (np.empty((6, 8), dtype=complex), TypeError, "dtype"),
        (np.empty((8, 6)).T, ValueError, "contiguous"),
        (np.empty((6, 16))[:, ::2], ValueError, "contiguous"),
        (ro, ValueError, "writeable"),
        ([[0.0] * 8] * 6, TypeError, "list"),
        (3.0, TypeError, "float"),
    ]


@pytest.mark.parametrize("bad,exc,word", bad_outs())
def test_bad_out_is_refused_naming_out(bad, exc, word):
    q = configs()
    before = np.array(bad, copy=True) if isinstance(bad, np.ndarray) else None
    with raises_naming("out", word, exc=exc):
        ROBOT.jacobian(q, out=bad)
    if before is not None and bad.flags.writeable:
        np.testing.assert_array_equal(np.asarray(bad), before)  # refused before any write


def test_q_errors_still_name_q_with_out():
    with raises_naming("q", exc=ValueError):
        ROBOT.jacobian(np.full(8, np.nan), out=np.empty((6, 8)))
    with raises_naming("q", exc=ValueError):
        ROBOT.forward(np.zeros(7), out=np.empty((5, 4, 4)))
