"""Forward and differential kinematics of tdcr.Robot, each checked against something
independent: central finite differences, integration of the backbone ODE, the pure-numpy
reference, the frame identities of ERRATA E17 and S9, and loops of single calls."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tdcr

from _kin_util import (
    CONVENTIONS,
    COORDINATES,
    KINDS,
    LENGTHS,
    RADII,
    fd_jacobians,
    random_configurations,
    rel_err,
    rz,
)
from oracles import reference as ref

TOTAL = sum(LENGTHS)


def make_robot(convention: str = "torsion_free", disks=None) -> tdcr.Robot:
    segs = [
        tdcr.Segment(l, r, disks=None if disks is None else d) for l, r, d in zip(LENGTHS, RADII, disks or (None,) * 3)
    ]
    return tdcr.Robot(segs, convention=convention)


ROBOTS = {c: make_robot(c) for c in CONVENTIONS}


def in_coords(q: np.ndarray, coordinates: str) -> np.ndarray:
    return q if coordinates == "kappa_phi" else ref.to_curvature(q)


# ---------------------------------------------------------------------------------------------
# Jacobians against central finite differences
# ---------------------------------------------------------------------------------------------
def _differentiable(convention, coordinates, q, upto):
    """The paper frame is not differentiable in curvature coordinates at κ = 0 (E17.2): FD only
    where every segment up to the point is well bent."""
    if convention == "paper" and coordinates == "curvature":
        return np.min(np.abs(q[0 : 2 * upto : 2])) >= 1.0
    return True


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_jacobian_at_frames_matches_fd(convention, coordinates):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(100 + CONVENTIONS.index(convention) * 2 + COORDINATES.index(coordinates))
    qs = random_configurations(rng, LENGTHS, 150, special_fraction=0.5)
    checked = 0
    for q in qs:
        qq = in_coords(q, coordinates)
        for point in (1, 2, 3):
            if not _differentiable(convention, coordinates, q, point):
                continue
            fd = fd_jacobians(lambda x, point=point: robot.forward(x, coordinates=coordinates)[point], qq)
            for kind in KINDS:
                j = robot.jacobian(qq, point, kind=kind, coordinates=coordinates)
                assert j.shape == (6, 6)
                assert rel_err(j, fd[kind]) < 1e-7, (kind, point, q.tolist())
                checked += 1
        # the default point is the tip
        if _differentiable(convention, coordinates, q, 3):
            tip = robot.jacobian(qq, coordinates=coordinates)
            assert np.array_equal(tip, robot.jacobian(qq, 3, coordinates=coordinates))
    assert checked > 300


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_jacobian_at_arc_lengths_matches_fd(convention, coordinates):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(200 + CONVENTIONS.index(convention) * 2 + COORDINATES.index(coordinates))
    qs = random_configurations(rng, LENGTHS, 100, special_fraction=0.5)
    boundaries = [0.0, LENGTHS[0], LENGTHS[0] + LENGTHS[1], TOTAL]
    for n, q in enumerate(qs):
        qq = in_coords(q, coordinates)
        s = boundaries[n % 4] if n % 3 == 0 else rng.uniform(0.0, TOTAL)
        seg = int(np.searchsorted(np.cumsum(LENGTHS), s)) + 1
        if not _differentiable(convention, coordinates, q, min(seg, 3)):
            continue
        fd = fd_jacobians(lambda x, s=s: robot.frame_at(x, s, coordinates=coordinates), qq)
        for kind in KINDS:
            j = robot.jacobian(qq, s=s, kind=kind, coordinates=coordinates)
            if s == 0.0:
                assert np.array_equal(j, np.zeros((6, 6)))
            else:
                assert rel_err(j, fd[kind]) < 1e-7, (kind, s, q.tolist())


def test_jacobian_of_base_frame_is_zero():
    for conv in CONVENTIONS:
        for kind in KINDS:
            assert np.array_equal(ROBOTS[conv].jacobian(np.ones(6), 0, kind=kind), np.zeros((6, 6)))


def test_paper_curvature_jacobian_refuses_straight_segment():
    q = np.array([0.0, 0.0, 3.0, 1.0, 2.0, 0.5])
    with pytest.raises(ValueError, match="q"):
        ROBOTS["paper"].jacobian(q, coordinates="curvature")
    # torsion-free is analytic there and matches FD exactly through κ = 0
    robot = ROBOTS["torsion_free"]
    fd = fd_jacobians(lambda x: robot.forward(x, coordinates="curvature")[3], q)
    for kind in KINDS:
        assert rel_err(robot.jacobian(q, kind=kind, coordinates="curvature"), fd[kind]) < 1e-7


def test_jacobian_distal_columns_are_zero():
    rng = np.random.default_rng(3)
    for q in random_configurations(rng, LENGTHS, 20):
        for conv in CONVENTIONS:
            j = ROBOTS[conv].jacobian(q, 1, kind="spatial")
            assert np.array_equal(j[:, 2:], np.zeros((6, 4)))
            j = ROBOTS[conv].jacobian(q, s=0.5 * LENGTHS[0])
            assert np.array_equal(j[:, 2:], np.zeros((6, 4)))


# ---------------------------------------------------------------------------------------------
# Forward kinematics: ODE, closed forms, orthonormality, frame_at, backbone
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_forward_matches_backbone_ode(convention, coordinates):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(300)
    n = 1000
    for q in random_configurations(rng, LENGTHS, 4, special_fraction=0.3):
        qq = in_coords(q, coordinates)
        frames, points = ref.integrate_backbone(LENGTHS, qq, convention, coordinates, steps_per_segment=n)
        assert np.max(np.abs(robot.forward(qq, coordinates=coordinates) - frames)) < 1e-9
        bb = robot.backbone(qq, points_per_segment=20, coordinates=coordinates)
        assert bb.shape == (3 * 20 + 1, 3)
        assert np.max(np.abs(bb - points[:: n // 20])) < 1e-9


def test_single_segment_matches_paper_closed_forms():
    """Eq (14) and (15) (with κ ≠ 0, where they are well defined)."""
    rng = np.random.default_rng(301)
    for _ in range(100):
        ell, kappa, phi = rng.uniform(0.05, 0.5), rng.uniform(0.5, 30.0), rng.uniform(-math.pi, math.pi)
        t = kappa * ell
        c, s = math.cos(phi), math.sin(phi)
        r14 = np.array(
            [
                [c * math.cos(t), -s, c * math.sin(t)],
                [s * math.cos(t), c, s * math.sin(t)],
                [-math.sin(t), 0.0, math.cos(t)],
            ]
        )
        p15 = np.array([c * (1 - math.cos(t)), s * (1 - math.cos(t)), math.sin(t)]) / kappa
        for conv in CONVENTIONS:
            tr = tdcr.Robot([tdcr.Segment(ell, 0.01)], convention=conv).forward([kappa, phi])
            assert tr.shape == (2, 4, 4)
            assert np.array_equal(tr[0], np.eye(4))
            expected_r = r14 if conv == "paper" else r14 @ rz(-phi)[:3, :3]
            assert np.allclose(tr[1, :3, :3], expected_r, rtol=0, atol=1e-14)
            assert np.allclose(tr[1, :3, 3], p15, rtol=0, atol=1e-14)
            assert np.array_equal(tr[1, 3], [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("t", [0.0, 1e-300, 1e-12, 1e-9, -1e-8, 1e-6])
def test_straight_and_nearly_straight_segment(t):
    """E3: finite at κ = 0 and accurate for tiny κ (compare with the Taylor expansion)."""
    ell = 0.2
    kappa = t / ell
    for conv in CONVENTIONS:
        robot = tdcr.Robot([tdcr.Segment(ell, 0.01)], convention=conv)
        tr = robot.forward([kappa, 0.7])[1]
        px = ell * (t / 2 - t**3 / 24)
        assert abs(tr[0, 3] - math.cos(0.7) * px) <= 1e-15 * abs(px) + 1e-300
        assert abs(tr[2, 3] - ell * (1 - t * t / 6)) <= 1e-16
        for kind in KINDS:
            assert np.all(np.isfinite(robot.jacobian([kappa, 0.7], kind=kind)))
    tr = ROBOTS["torsion_free"].forward(np.zeros(6))
    for k in range(4):
        expected = np.eye(4)
        expected[2, 3] = sum(LENGTHS[:k])
        assert np.allclose(tr[k], expected, rtol=0, atol=1e-16)


def _orthonormal_error(frames: np.ndarray) -> float:
    r = frames[..., :3, :3]
    eye = np.eye(3)
    err = np.max(np.abs(np.einsum("...ji,...jk->...ik", r, r) - eye))
    det = np.linalg.det(r)
    return max(err, float(np.max(np.abs(det - 1.0))))


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_rotations_are_orthonormal(convention):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(302)
    qs = random_configurations(rng, LENGTHS, 200)
    wild = np.column_stack([rng.uniform(-1e3, 1e3, (100, 3)), rng.uniform(-1e3, 1e3, (100, 3))])[:, [0, 3, 1, 4, 2, 5]]
    for q in np.vstack([qs, wild]):
        for coords in COORDINATES:
            qq = in_coords(q, coords)
            assert _orthonormal_error(robot.forward(qq, coordinates=coords)) < 1e-12
            assert _orthonormal_error(robot.frame_at(qq, rng.uniform(0, TOTAL), coordinates=coords)) < 1e-12
    disk_robot = make_robot("torsion_free", disks=(10, 7, 5))
    for q in qs[:50]:
        assert _orthonormal_error(disk_robot.disk_frames(q)) < 1e-12


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_frame_at_consistent_with_forward_and_backbone(convention):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(303)
    ends = np.concatenate([[0.0], np.cumsum(LENGTHS)])
    for q in random_configurations(rng, LENGTHS, 30):
        frames = robot.forward(q)
        for k in range(4):
            assert np.allclose(robot.frame_at(q, ends[k]), frames[k], rtol=0, atol=1e-14)
        assert np.array_equal(robot.frame_at(q, 0.0), np.eye(4))
        pps = 7
        bb = robot.backbone(q, pps)
        assert bb.shape == (3 * pps + 1, 3)
        for i in range(3):
            for j in range(1, pps + 1):
                s = ends[i] + LENGTHS[i] * j / pps
                assert np.allclose(bb[1 + i * pps + j - 1], robot.frame_at(q, s)[:3, 3], rtol=0, atol=1e-14)
        assert np.array_equal(bb[0], np.zeros(3))
        # default points_per_segment is 20
        assert robot.backbone(q).shape == (3 * 20 + 1, 3)


# ---------------------------------------------------------------------------------------------
# Against the pure-numpy reference
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_agrees_with_reference(convention, coordinates):
    robot = ROBOTS[convention]
    rng = np.random.default_rng(400)
    for q in random_configurations(rng, LENGTHS, 60):
        qq = in_coords(q, coordinates)
        assert (
            np.max(
                np.abs(robot.forward(qq, coordinates=coordinates) - ref.forward(LENGTHS, qq, convention, coordinates))
            )
            < 1e-12
        )
        s = rng.uniform(0, TOTAL)
        assert (
            np.max(
                np.abs(
                    robot.frame_at(qq, s, coordinates=coordinates)
                    - ref.frame_at(LENGTHS, qq, s, convention, coordinates)
                )
            )
            < 1e-12
        )
        if convention == "paper" and coordinates == "curvature" and np.min(np.abs(q[0::2])) == 0.0:
            continue
        for kind in KINDS:
            for point in (1, 2, 3):
                j = robot.jacobian(qq, point, kind=kind, coordinates=coordinates)
                jr = ref.jacobian(LENGTHS, qq, point, kind, convention, coordinates)
                assert np.max(np.abs(j - jr)) <= 1e-12 * max(1.0, np.max(np.abs(jr)))
            j = robot.jacobian(qq, s=s, kind=kind, coordinates=coordinates)
            jr = ref.jacobian(LENGTHS, qq, None, kind, convention, coordinates, s=s)
            assert np.max(np.abs(j - jr)) <= 1e-12 * max(1.0, np.max(np.abs(jr)))


def test_disk_frames_agree_with_reference_and_arc():
    robot = make_robot("torsion_free", disks=(10, 7, 5))
    rng = np.random.default_rng(401)
    for q in random_configurations(rng, LENGTHS, 20):
        for coords in COORDINATES:
            qq = in_coords(q, coords)
            d = robot.disk_frames(qq, coordinates=coords)
            assert d.shape == (1 + 22, 4, 4)
            assert np.max(np.abs(d - ref.disk_frames(LENGTHS, qq, (10, 7, 5), coords))) < 1e-12
        # the end disk of each segment has the constant-curvature orientation
        frames = robot.forward(q)
        for k, idx in enumerate([0, 10, 17, 22]):
            assert np.allclose(d[idx][:3, :3], frames[k][:3, :3], rtol=0, atol=1e-12)
        # positions converge to the arc as O(1/n²)
        errs = [np.max(np.abs(robot.disk_frames(q, n)[-1][:3, 3] - frames[-1][:3, 3])) for n in (8, 16, 32)]
        if errs[0] > 1e-12:
            assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0


# ---------------------------------------------------------------------------------------------
# Conventions (ERRATA E17) and the sign of κ (S9)
# ---------------------------------------------------------------------------------------------
def test_paper_frames_are_rolled_torsion_free_frames():
    """∏T_paper(κ_i, φ_i) = [∏T_tf(κ_i, ψ_i)]·Rz(ψ_k) with ψ_i = φ_1 + … + φ_i, at every k."""
    rng = np.random.default_rng(500)
    for q in random_configurations(rng, LENGTHS, 100):
        psi = np.cumsum(q[1::2])
        q_tf = q.copy()
        q_tf[1::2] = psi
        paper = ROBOTS["paper"].forward(q)
        tf = ROBOTS["torsion_free"].forward(q_tf)
        for k in range(1, 4):
            assert np.allclose(paper[k], tf[k] @ rz(psi[k - 1]), rtol=0, atol=1e-12)
        # one segment: same position, orientation rolled by φ about the tangent
        single_p = ROBOTS["paper"].forward(q)[1]
        single_t = ROBOTS["torsion_free"].forward(q)[1]
        assert np.allclose(single_p[:3, 3], single_t[:3, 3], rtol=0, atol=1e-15)
        assert np.allclose(single_p, single_t @ rz(q[1]), rtol=0, atol=1e-14)


@settings(max_examples=60, deadline=None)
@given(
    kappa=st.floats(-60, 60, allow_nan=False),
    phi=st.floats(-10, 10, allow_nan=False),
    seg=st.integers(0, 2),
    base=st.lists(st.floats(-20, 20, allow_nan=False), min_size=6, max_size=6),
)
def test_kappa_sign_symmetry(kappa, phi, seg, base):
    """S9: torsion-free T(−κ, φ+π) = T(κ, φ); paper frame only up to a roll Rz(π), which the
    next segment's φ absorbs."""
    q = np.array(base)
    q[2 * seg], q[2 * seg + 1] = kappa, phi
    flipped = q.copy()
    flipped[2 * seg], flipped[2 * seg + 1] = -kappa, phi + math.pi
    tf = ROBOTS["torsion_free"]
    assert np.allclose(tf.forward(flipped), tf.forward(q), rtol=0, atol=1e-12)
    paper = ROBOTS["paper"]
    fp, fq = paper.forward(flipped), paper.forward(q)
    assert np.allclose(fp[seg + 1], fq[seg + 1] @ rz(math.pi), rtol=0, atol=1e-12)
    if seg < 2:
        flipped[2 * seg + 3] -= math.pi
        assert np.allclose(paper.forward(flipped)[seg + 2 :], fq[seg + 2 :], rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Batches equal loops bit for bit
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 5, 200])
@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_forward_batch_equals_loop(n, convention, coordinates):
    robot = ROBOTS[convention]
    qs = in_coords(random_configurations(np.random.default_rng(600 + n), LENGTHS, n), coordinates)
    batch = robot.forward(qs, coordinates=coordinates)
    assert batch.shape == (n, 4, 4, 4)
    assert np.array_equal(batch, np.array([robot.forward(q, coordinates=coordinates) for q in qs]))


@pytest.mark.parametrize("n", [3, 150])
def test_other_batches_equal_loop(n):
    """The Robot docstring: a leading axis on q is a batch, identical to a loop."""
    robot = make_robot("torsion_free", disks=(10, 7, 5))
    qs = random_configurations(np.random.default_rng(700 + n), LENGTHS, n, signed=False, theta_max=2.5)
    calls = {
        "backbone": lambda q: robot.backbone(q, 5),
        "frame_at": lambda q: robot.frame_at(q, 0.3),
        "jacobian": lambda q: robot.jacobian(q, 2, kind="body"),
        "jacobian_s": lambda q: robot.jacobian(q, s=0.41),
        "disk_frames": lambda q: robot.disk_frames(q),
    }
    for name, f in calls.items():
        assert np.array_equal(f(qs), np.array([f(q) for q in qs])), name


def test_conversion_batches():
    qs = random_configurations(np.random.default_rng(800), LENGTHS, 100)
    qc = tdcr.to_curvature(qs)
    assert np.array_equal(qc, np.array([tdcr.to_curvature(q) for q in qs]))
    assert np.allclose(qc, ref.to_curvature(qs), rtol=0, atol=1e-15)
    back = tdcr.to_kappa_phi(qc)
    assert np.array_equal(back, np.array([tdcr.to_kappa_phi(q) for q in qc]))
    assert np.all(back[:, 0::2] >= 0.0)
    assert np.all(np.abs(back[:, 1::2]) <= math.pi)
    assert np.allclose(tdcr.to_curvature(back), qc, rtol=0, atol=1e-13)
    assert np.allclose(back[:, 0::2], np.abs(qs[:, 0::2]), rtol=1e-15, atol=0)
    assert np.array_equal(tdcr.to_kappa_phi(np.zeros(6)), np.zeros(6))
