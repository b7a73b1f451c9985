"""The binding's single-call fast path (src/python/convert.rs: `fast_vector`, `fast_new_array`,
`input_vector`; used by the q-to-array methods and by `dcm_step`).

A q (or tendon-length) argument that is exactly a 1-D, C-contiguous, aligned numpy float64
array skips the general conversion, and its result array is made straight from numpy's C API.
Every other input takes the general path. Both must give the same bits, the same errors, and a
result that is a new, writeable, C-contiguous float64 array the caller owns; the input is
never written."""

import numpy as np
import pytest

import tdcr

M = 3


@pytest.fixture(scope="module")
def robot() -> tdcr.Robot:
    return tdcr.Robot.uniform(M, 0.2, 0.015)


@pytest.fixture(scope="module")
def q() -> np.ndarray:
    return np.array([1.5, 0.3, 1.7, 0.9, 1.9, 1.5])


# (method, keyword arguments) of every single-call entry point that maps q to an array
CALLS = [
    ("forward", {}),
    ("backbone", {}),
    ("frame_at", {"s": 0.3}),
    ("disk_frames", {"disks_per_segment": 5}),
    ("jacobian", {}),
    ("jacobian", {"kind": "spatial"}),
    ("jacobian", {"kind": "body"}),
    ("jacobian", {"point": 1}),
    ("tendon_lengths", {}),
    ("tendon_length_jacobian", {}),
]


def general_path_inputs(q: np.ndarray):
    """The same values in forms the fast path does not take."""
    padded = np.zeros(2 * q.size)
    padded[::2] = q
    big_endian = q.astype(">f8")
    unaligned = np.frombuffer(b"\0" + q.tobytes(), dtype=np.float64, offset=1)
    assert not unaligned.flags.aligned

    class Sub(np.ndarray):
        pass

    return {
        "list": q.tolist(),
        "strided view": padded[::2],
        "big-endian": big_endian,
        "unaligned": unaligned,
        "subclass": q.view(Sub),
        "read-only": np.frombuffer(q.tobytes(), dtype=np.float64),
    }


def owned_result(y: np.ndarray, shape) -> None:
    assert type(y) is np.ndarray and y.dtype == np.float64 and y.shape == shape
    assert y.flags.c_contiguous and y.flags.writeable and y.flags.owndata


@pytest.mark.parametrize("method,kwargs", CALLS, ids=[f"{m}{k or ''}" for m, k in CALLS])
def test_fast_and_general_paths_agree_bit_for_bit(robot, q, method, kwargs):
    f = getattr(robot, method)
    before = q.copy()
    fast = f(q, **kwargs)
    assert np.array_equal(q, before)  # the input is not written
    owned_result(fast, fast.shape)
    assert fast.size > 0
    for name, x in general_path_inputs(q).items():
        slow = f(x, **kwargs)
        assert np.array_equal(slow.view(np.int64), fast.view(np.int64)), name
    # each call returns a new array
    again = f(q, **kwargs)
    assert again is not fast and not np.shares_memory(again, fast)
    again[...] = 0.0
    assert np.array_equal(f(q, **kwargs), fast)


@pytest.mark.parametrize("method", ["forward", "jacobian", "tendon_lengths"])
def test_fast_path_errors_match_the_general_path(robot, q, method):
    f = getattr(robot, method)
    bad = q.copy()
    bad[3] = np.nan
    with pytest.raises(tdcr.TdcrError) as fast:
        f(bad)
    with pytest.raises(tdcr.TdcrError) as slow:
        f(bad.tolist())
    assert str(fast.value) == str(slow.value)
    # a float64 vector of the wrong length is the general path's ShapeError
    with pytest.raises(tdcr.ShapeError, match="q"):
        f(np.zeros(2 * M + 1))


def test_tendon_length_arguments_take_the_fast_path_too(robot, q):
    lengths = robot.tendon_lengths(q)
    assert lengths.dtype == np.float64 and lengths.ndim == 1
    fast = robot.configuration(lengths)
    slow = robot.configuration(lengths.tolist())
    assert np.array_equal(fast.view(np.int64), slow.view(np.int64))
    assert np.allclose(fast, q, atol=1e-9)
    for method in ("actuation_jacobian", "tendon_jacobian"):
        fast = getattr(robot, method)(lengths)
        slow = getattr(robot, method)(lengths.tolist())
        assert np.array_equal(fast.view(np.int64), slow.view(np.int64)), method


def test_dcm_step_takes_the_fast_path_for_q_and_the_tip_velocity(robot, q):
    v = np.array([0.01, -0.02, 0.005])
    fast = tdcr.dcm_step(robot, q, v)
    owned_result(fast, (2 * M,))
    for name, x in general_path_inputs(q).items():
        for vv in (v, v.tolist(), v.astype(">f8")):
            slow = tdcr.dcm_step(robot, x, vv)
            assert np.array_equal(slow.view(np.int64), fast.view(np.int64)), name
    with pytest.raises(tdcr.ShapeError, match="tip_velocity"):
        tdcr.dcm_step(robot, q, np.zeros(4))
    with pytest.raises(tdcr.ShapeError, match="q"):
        tdcr.dcm_step(robot, np.zeros(2 * M + 2), v)
