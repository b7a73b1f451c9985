"""The batched forward / jacobian (structure-of-arrays SIMD kernels in the core) against a loop of
single calls: bit-identical (compared as int64 bit patterns, so the bound is 0 ulp), on random
and edge configurations: κ = 0 and −0, tiny κ, both sides of the series cut-off κℓ = 1, half
bend angles at multiples of π/2 (the sine's reduction branches), |φ| > π, angles beyond the
lane sine's range (the single-call path), every kind, point and convention, and batch sizes
that are not a multiple of the lane width (4 with AVX2, 8 with AVX-512), including 0 and 1."""

import math

import numpy as np
import pytest

import tdcr

LENGTHS = (0.12, 0.2, 0.15, 0.1, 0.25, 0.18)
SIZES = (0, 1, 3, 4, 5, 7, 8, 9, 63, 64, 65, 257)


def make_robot(m: int, convention: str) -> tdcr.Robot:
    return tdcr.Robot([tdcr.Segment(l, 0.01) for l in LENGTHS[:m]], convention=convention)


def edge_values(length: float):
    kappas = [
        0.0,
        -0.0,
        1e-300,
        1e-20,
        1e-9,
        1.0 / length,
        np.nextafter(1.0 / length, 0.0),
        np.nextafter(1.0 / length, 2.0),
        -3.0,
        25.0,
        1e5,
    ]
    for j in range(1, 10):
        c = j * math.pi / length
        kappas += [c, np.nextafter(c, 0.0), np.nextafter(c, 1e9), -c]
    phis = [0.0, -0.0, 1e-300, math.pi, -math.pi, np.nextafter(math.pi, 4.0), 3.5, -7.0, 100.0]
    return kappas, phis


def configurations(robot: tdcr.Robot, n: int, seed: int, wild: bool = False) -> np.ndarray:
    rng = np.random.default_rng(seed)
    m = len(robot.segments)
    q = np.empty((n, 2 * m))
    q[:, 0::2] = rng.uniform(-2.0, 8.0, (n, m))
    q[:, 1::2] = rng.uniform(-math.pi, math.pi, (n, m))
    for i, seg in enumerate(robot.segments):
        kappas, phis = edge_values(seg.length)
        if wild:
            kappas, phis = kappas + [1e7 / seg.length, 1e12], phis + [1e7, 1e14]
        pick = rng.random(n)
        k_idx = rng.integers(0, len(kappas), n)
        p_idx = rng.integers(0, len(phis), n)
        q[pick < 0.3, 2 * i] = np.asarray(kappas)[k_idx[pick < 0.3]]
        q[pick > 0.75, 2 * i + 1] = np.asarray(phis)[p_idx[pick > 0.75]]
    return q


def assert_bits_equal(a: np.ndarray, b: np.ndarray, what: str):
    assert a.shape == b.shape, what
    diff = a.view(np.int64) != b.view(np.int64)
    if diff.any():
        i = np.argwhere(diff)[0]
        pytest.fail(f"{what}: first difference at {tuple(i)}: {a[tuple(i)]!r} vs {b[tuple(i)]!r}")


@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
@pytest.mark.parametrize("m", [1, 3, 6])
@pytest.mark.parametrize("wild", [False, True])
def test_forward_batch_is_bit_identical(convention, m, wild):
    robot = make_robot(m, convention)
    for n in SIZES:
        q = configurations(robot, n, seed=n + 10 * m, wild=wild)
        for coordinates in ("kappa_phi", "curvature"):
            qc = q if coordinates == "kappa_phi" else tdcr.to_curvature(q) if n else q
            batch = robot.forward(qc, coordinates=coordinates)
            assert batch.shape == (n, m + 1, 4, 4)
            loop = np.array([robot.forward(x, coordinates=coordinates) for x in qc]).reshape(batch.shape)
            assert_bits_equal(batch, loop, f"forward {coordinates} n={n}")


@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
@pytest.mark.parametrize("m", [1, 3, 6])
@pytest.mark.parametrize("kind", ["hybrid", "spatial", "body"])
def test_jacobian_batch_is_bit_identical(convention, m, kind):
    robot = make_robot(m, convention)
    total = robot.total_length
    points = [dict(point=k) for k in range(m + 1)] + [dict(s=s) for s in (0.0, 0.37 * total, total)]
    for n in SIZES:
        for wild in (False, True):
            q = configurations(robot, n, seed=n + 100 * m, wild=wild)
            for where in points:
                batch = robot.jacobian(q, kind=kind, **where)
                assert batch.shape == (n, 6, 2 * m)
                loop = np.array([robot.jacobian(x, kind=kind, **where) for x in q]).reshape(batch.shape)
                assert_bits_equal(batch, loop, f"jacobian {kind} {where} n={n} wild={wild}")


def test_batch_into_out_matches():
    robot = make_robot(6, "torsion_free")
    q = configurations(robot, 101, seed=5)
    out = np.full((101, 6, 12), np.nan)
    res = robot.jacobian(q, out=out)
    assert res is out
    assert_bits_equal(out, np.array([robot.jacobian(x) for x in q]), "jacobian out=")
    fout = np.full((101, 7, 4, 4), np.nan)
    robot.forward(q, out=fout)
    assert_bits_equal(fout, np.array([robot.forward(x) for x in q]), "forward out=")


@pytest.mark.parametrize("bad_row", [0, 2, 5, 99])
def test_invalid_row_error_names_q(bad_row):
    robot = make_robot(3, "torsion_free")
    q = configurations(robot, 100, seed=1)
    q[bad_row, 3] = np.nan
    q_before = q.copy()
    for call in (robot.jacobian, robot.forward):
        with pytest.raises(ValueError, match="q"):
            call(q)
    assert_bits_equal(q, q_before, "input not mutated")
