"""The tendon maps of tdcr.Robot (§II.B, ERRATA C.3, E4–E7, E13, E19, S1, S2, S8, S10), each
checked against something independent: round trips, finite differences, the paper's closed
forms (26) with atan2 and (31), the disk-chain geometry, and the pure-numpy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tdcr

from _kin_util import (
    COORDINATES,
    DISKS,
    KINDS,
    LENGTHS,
    RADII,
    fd_vector_jacobian,
    q_diff,
    random_configurations,
    rel_err,
    wrap,
)
from oracles import reference as ref

ANGLES = {
    "default3": None,
    "uneven3": [0.3, 2.0, 4.4],
    "five": [0.1, 1.0, 2.5, 3.9, 5.0],
}


def make_robot(angles=None, disks=None, convention="torsion_free") -> tdcr.Robot:
    segs = [
        tdcr.Segment(l, r, tendon_angles=angles, disks=None if disks is None else d)
        for l, r, d in zip(LENGTHS, RADII, disks or (None,) * 3)
    ]
    return tdcr.Robot(segs, convention=convention)


def admissible(rng, n, theta_max=2.5):
    """Configurations with κR < 1 for every tendon passage (κ ≤ 40/m, R ≤ 0.015 m)."""
    qs = random_configurations(rng, LENGTHS, n, special_fraction=0.3, signed=False, theta_max=theta_max)
    qs[:, 0::2] = np.minimum(qs[:, 0::2], 40.0)
    return qs


CASES = [(a, d) for a in ANGLES for d in (None, DISKS)]
CASE_IDS = [f"{a}-{'disks' if d else 'arcs'}" for a, d in CASES]


def assert_same_configuration(got, want, atol=1e-9):
    """κ equal, φ equal modulo 2π where κ > 0 (φ is undefined at κ = 0)."""
    d = q_diff(got, want)
    assert np.max(np.abs(d[0::2])) < atol
    assert np.max(np.abs(d[1::2] * np.asarray(want)[0::2])) < atol


# ---------------------------------------------------------------------------------------------
# Round trips and agreement with the reference
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
def test_round_trip(angles, disks, reference):
    robot = make_robot(ANGLES[angles], disks)
    rng = np.random.default_rng(1)
    for q in admissible(rng, 60):
        lengths = robot.tendon_lengths(q, reference)
        assert lengths.shape == (robot.n_tendons,)
        back = robot.configuration(lengths, reference)
        assert np.all(back[0::2] >= 0.0)
        assert np.all((back[1::2] > -math.pi) & (back[1::2] <= math.pi))
        assert_same_configuration(back, q)
        # curvature coordinates both ways
        qc = ref.to_curvature(q)
        assert np.allclose(robot.tendon_lengths(qc, reference, coordinates="curvature"), lengths, rtol=0, atol=1e-15)
        back_c = robot.configuration(lengths, reference, coordinates="curvature")
        assert np.allclose(back_c, qc, rtol=0, atol=1e-9)


@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_agrees_with_reference(angles, disks, reference, coordinates):
    robot = make_robot(ANGLES[angles], disks)
    rng = np.random.default_rng(2)
    for q in admissible(rng, 30):
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)
        lengths = robot.tendon_lengths(qq, reference, coordinates=coordinates)
        want = ref.tendon_lengths(LENGTHS, RADII, ANGLES[angles], qq, reference, coordinates, disks)
        assert np.max(np.abs(lengths - want)) < 1e-12
        jl = robot.tendon_length_jacobian(qq, reference, coordinates=coordinates)
        jl_ref = ref.tendon_length_jacobian(LENGTHS, RADII, ANGLES[angles], qq, reference, coordinates, disks)
        assert np.max(np.abs(jl - jl_ref)) < 1e-12
        back = robot.configuration(lengths, reference, coordinates=coordinates)
        back_ref = ref.configuration(LENGTHS, RADII, lengths, reference, coordinates, ANGLES[angles], disks)
        if coordinates == "kappa_phi":
            assert_same_configuration(back, back_ref, atol=1e-10)
        else:
            assert np.max(np.abs(back - back_ref)) < 1e-11


@settings(max_examples=80, deadline=None)
@given(
    kappa=st.lists(st.floats(0.0, 40.0), min_size=3, max_size=3),
    phi=st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
    reference=st.sampled_from(["segment", "base"]),
    case=st.sampled_from(CASES),
)
def test_round_trip_property(kappa, phi, reference, case):
    _angles, _disks = case
    robot = ROBOT_CACHE[case]
    q = np.ravel(np.column_stack([kappa, phi]))
    back = robot.configuration(robot.tendon_lengths(q, reference), reference)
    assert_same_configuration(back, q, atol=1e-8)


ROBOT_CACHE = {case: make_robot(ANGLES[case[0]], case[1]) for case in CASES}


def test_signed_curvature_comes_back_positive():
    """S9: (−κ, φ) is the same shape as (κ, φ + π); configuration returns κ ≥ 0."""
    robot = make_robot()
    q = np.array([-10.0, 0.4, 5.0, -2.0, -20.0, 3.0])
    back = robot.configuration(robot.tendon_lengths(q, "segment"), "segment")
    flipped = np.array([10.0, 0.4 + math.pi, 5.0, -2.0, 20.0, 3.0 + math.pi])
    assert_same_configuration(back, flipped)


@pytest.mark.parametrize("angles", list(ANGLES))
def test_phi_range_at_pi(angles):
    """The documented range is φ ∈ (−π, π]: bending toward −x must come back as +π, also when
    round-off makes κy a tiny negative number (atan2 then rounds to −π)."""
    robot = tdcr.Robot([tdcr.Segment(0.2, 0.015, tendon_angles=ANGLES[angles])])
    for kappa in np.linspace(0.5, 40.0, 200):
        _kappa_back, phi = robot.configuration(robot.tendon_lengths([kappa, math.pi], "segment"), "segment")
        assert -math.pi < phi <= math.pi, (kappa, phi)
        assert abs(wrap(phi - math.pi)) < 1e-9


def test_l2_equals_l3():
    """S2, E4: with l2 = l3 exactly, φ = ±π/2 and no division by zero."""
    robot = tdcr.Robot([tdcr.Segment(0.2, 0.015)])
    for a in (1e-4, 3e-3, -2e-3):
        lengths = np.array([0.2 + a, 0.2 - a / 2, 0.2 - a / 2])
        kappa, phi = robot.configuration(lengths, "segment")
        assert abs(phi - math.copysign(math.pi / 2, a)) < 1e-12
        k_ref, _phi_ref = ref.closed_form_configuration(*lengths, 0.015)
        assert abs(kappa - k_ref) < 1e-12 * k_ref
        assert np.allclose(robot.tendon_lengths([kappa, phi], "segment"), lengths, rtol=0, atol=1e-15)


@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
def test_straight_robot(angles, disks, reference):
    """κ = 0: the tendon lengths are the straight ones, and configuration returns κ = 0 with
    φ = 0 (E4). Equal lengths describe an exactly straight segment."""
    robot = make_robot(ANGLES[angles], disks)
    lengths = robot.tendon_lengths(np.zeros(6), reference)
    straight = ref.tendon_lengths(LENGTHS, RADII, ANGLES[angles], np.zeros(6), reference, disks=disks)
    assert np.allclose(lengths, straight, rtol=0, atol=1e-15)
    q = robot.configuration(lengths, reference)
    assert np.max(np.abs(q[0::2])) < 1e-12
    assert np.array_equal(q, np.zeros(6)), q
    # curvature coordinates are continuous there: round-off level is enough
    assert np.allclose(robot.configuration(lengths, reference, coordinates="curvature"), 0.0, rtol=0, atol=1e-12)


def test_straight_segment_among_bent_ones():
    robot = make_robot()
    q = np.array([5.0, 1.0, 0.0, 0.0, 12.0, -2.0])
    back = robot.configuration(robot.tendon_lengths(q, "base"), "base")
    assert_same_configuration(back, q, atol=1e-10)
    assert abs(back[2]) < 1e-12


# ---------------------------------------------------------------------------------------------
# Jacobians of the tendon maps
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_tendon_length_jacobian_matches_fd(angles, disks, reference, coordinates):
    robot = make_robot(ANGLES[angles], disks)
    rng = np.random.default_rng(3)
    for q in admissible(rng, 25):
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)
        j = robot.tendon_length_jacobian(qq, reference, coordinates=coordinates)
        assert j.shape == (robot.n_tendons, 6)
        fd = fd_vector_jacobian(lambda x: robot.tendon_lengths(x, reference, coordinates=coordinates), qq)
        assert rel_err(j, fd) < 1e-7


@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_actuation_jacobian_matches_fd_of_configuration(angles, disks, reference, coordinates):
    robot = make_robot(ANGLES[angles], disks)
    rng = np.random.default_rng(4)
    tol = 1e-3  # FD steps leave the admissible set by ~h; allow that much extension
    for q in admissible(rng, 20):
        if coordinates == "kappa_phi":
            q[0::2] = np.maximum(q[0::2], 2.0)  # φ is not differentiable at κ = 0 (S1)
        lengths = robot.tendon_lengths(q, reference)
        ja = robot.actuation_jacobian(lengths, reference, coordinates=coordinates, tolerance=tol)
        assert ja.shape == (6, robot.n_tendons)
        fd = fd_vector_jacobian(
            lambda x: robot.configuration(x, reference, coordinates=coordinates, tolerance=tol), lengths, h=1e-7
        )
        assert rel_err(ja, fd) < 1e-6


@pytest.mark.parametrize("angles,disks", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_actuation_jacobian_inverts_tendon_length_jacobian(angles, disks, reference, coordinates):
    """On admissible velocities l̇ = J_L q̇ (S8), J_a J_L = I (2m × 2m) (E13 check)."""
    robot = make_robot(ANGLES[angles], disks)
    rng = np.random.default_rng(5)
    for q in admissible(rng, 25):
        if coordinates == "kappa_phi":
            q[0::2] = np.maximum(q[0::2], 1.0)
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)
        lengths = robot.tendon_lengths(qq, reference, coordinates=coordinates)
        ja = robot.actuation_jacobian(lengths, reference, coordinates=coordinates)
        jl = robot.tendon_length_jacobian(qq, reference, coordinates=coordinates)
        assert np.allclose(ja @ jl, np.eye(6), rtol=0, atol=1e-9)


def test_actuation_jacobian_refuses_straight_segment_in_kappa_phi():
    robot = make_robot()
    lengths = robot.tendon_lengths(np.array([5.0, 1.0, 0.0, 0.0, 3.0, 2.0]), "segment")
    with pytest.raises(ValueError, match="lengths"):
        robot.actuation_jacobian(lengths, "segment")
    ja = robot.actuation_jacobian(lengths, "segment", coordinates="curvature")
    assert np.all(np.isfinite(ja))


def test_actuation_jacobian_refuses_all_straight_in_kappa_phi():
    """All segments straight (equal lengths): φ is undefined everywhere (S1)."""
    robot = make_robot()
    lengths = robot.tendon_lengths(np.zeros(6), "segment")
    with pytest.raises(ValueError, match="lengths"):
        robot.actuation_jacobian(lengths, "segment")


def test_actuation_jacobian_rows_match_corrected_e13():
    """E13 for one 3-tendon arc segment: ∂φ/∂l = √3/(2Q)·[l2−l3, l3−l1, l1−l2], and the κ row
    along admissible directions (Σl̇ = 0) is that of κ = 2√Q/(3Rℓ)."""
    ell, r = 0.2, 0.015
    robot = tdcr.Robot([tdcr.Segment(ell, r)])
    rng = np.random.default_rng(6)
    for _ in range(50):
        q = np.array([rng.uniform(0.5, 40.0), rng.uniform(-math.pi, math.pi)])
        l1, l2, l3 = lengths = robot.tendon_lengths(q, "segment")
        big_q = 0.5 * ((l1 - l2) ** 2 + (l2 - l3) ** 2 + (l3 - l1) ** 2)
        ja = robot.actuation_jacobian(lengths, "segment")
        dphi = math.sqrt(3.0) / (2.0 * big_q) * np.array([l2 - l3, l3 - l1, l1 - l2])
        assert np.allclose(ja[1], dphi, rtol=1e-9, atol=0)
        dkappa = np.array([2 * l1 - l2 - l3, 2 * l2 - l1 - l3, 2 * l3 - l1 - l2]) / (3 * r * ell * math.sqrt(big_q))
        v = rng.normal(size=3)
        v -= v.mean()
        assert abs(ja[0] @ v - dkappa @ v) < 1e-9 * np.linalg.norm(dkappa) * np.linalg.norm(v)


@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("disks", [None, DISKS])
def test_tendon_jacobian_is_jacobian_times_actuation_jacobian(reference, disks):
    for conv in ("torsion_free", "paper"):
        robot = make_robot(None, disks, conv)
        rng = np.random.default_rng(7)
        for q in admissible(rng, 15):
            q[0::2] = np.maximum(q[0::2], 1.0)
            lengths = robot.tendon_lengths(q, reference)
            qs = robot.configuration(lengths, reference)
            ja = robot.actuation_jacobian(lengths, reference)
            ja_c = robot.actuation_jacobian(lengths, reference, coordinates="curvature")
            qc = robot.configuration(lengths, reference, coordinates="curvature")
            for kind in KINDS:
                for point in (None, 1, 2):
                    jt = robot.tendon_jacobian(lengths, point, kind=kind, reference=reference)
                    assert jt.shape == (6, robot.n_tendons)
                    want = robot.jacobian(qs, point, kind=kind) @ ja
                    assert np.allclose(jt, want, rtol=0, atol=1e-10 * max(1.0, np.max(np.abs(want))))
                    want_c = robot.jacobian(qc, point, kind=kind, coordinates="curvature") @ ja_c
                    assert np.allclose(jt, want_c, rtol=0, atol=1e-9 * max(1.0, np.max(np.abs(want))))
                jt = robot.tendon_jacobian(lengths, s=0.3, kind=kind, reference=reference)
                assert np.allclose(jt, robot.jacobian(qs, s=0.3, kind=kind) @ ja, rtol=0, atol=1e-10)


# ---------------------------------------------------------------------------------------------
# The paper's closed forms and the disk (chord) law
# ---------------------------------------------------------------------------------------------
def test_closed_forms_26_31_agree_for_three_tendons():
    """Eq (26) with atan2 (E4) and eq (31) with Q in its non-cancelling form, evaluated here."""
    robot = make_robot()
    rng = np.random.default_rng(8)
    for q in admissible(rng, 100):
        lengths = robot.tendon_lengths(q, "segment")
        back = robot.configuration(lengths, "segment")
        for i in range(3):
            l1, l2, l3 = lengths[3 * i : 3 * i + 3]
            big_q = 0.5 * ((l1 - l2) ** 2 + (l2 - l3) ** 2 + (l3 - l1) ** 2)
            kappa = 2.0 * math.sqrt(big_q) / (RADII[i] * (l1 + l2 + l3))
            phi = math.atan2(2 * l1 - l2 - l3, math.sqrt(3.0) * (l2 - l3))
            assert abs(back[2 * i] - kappa) < 1e-10
            if kappa > 1e-6:
                assert abs(wrap(back[2 * i + 1] - phi)) < 1e-9
            # D1: the tendon map is linear in curvature coordinates
            kx = math.sqrt(3.0) * (l2 - l3) / (RADII[i] * (l1 + l2 + l3))
            ky = (2 * l1 - l2 - l3) / (RADII[i] * (l1 + l2 + l3))
            assert abs(kx - kappa * math.cos(phi)) < 1e-10 and abs(ky - kappa * math.sin(phi)) < 1e-10


def test_disk_lengths_follow_chord_geometry():
    """E7: the disk law equals the sum of straight chords between the holes of consecutive disk
    frames of tdcr's own disk chain, for every tendon and the base reference."""
    robot = make_robot(ANGLES["five"], DISKS)
    rng = np.random.default_rng(9)
    starts = np.concatenate([[0], np.cumsum(DISKS)])
    for q in admissible(rng, 20):
        frames = robot.disk_frames(q)
        lengths = robot.tendon_lengths(q, "base")
        own = robot.tendon_lengths(q, "segment")
        row = 0
        for i, seg in enumerate(robot.segments):
            for beta in seg.tendon_angles:
                hole = np.array([RADII[i] * math.cos(beta), RADII[i] * math.sin(beta), 0.0, 1.0])
                pts = np.array([(f @ hole)[:3] for f in frames[: starts[i + 1] + 1]])
                chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
                assert abs(chords.sum() - lengths[row]) < 1e-12
                assert abs(chords[starts[i] :].sum() - own[row]) < 1e-12
                row += 1


def test_disk_lengths_fed_to_arc_law_give_tangent_curvature():
    """E7: (31) applied to disk-chord lengths returns 2·tan(δ/2)/ds, not κ."""
    n, ell, r = 8, 0.2, 0.015
    disk_robot = tdcr.Robot([tdcr.Segment(ell, r, disks=n)])
    arc_robot = tdcr.Robot([tdcr.Segment(ell, r)])
    rng = np.random.default_rng(10)
    ds = ell / n
    for _ in range(50):
        kappa, phi = rng.uniform(0.5, 40.0), rng.uniform(-math.pi, math.pi)
        lengths = disk_robot.tendon_lengths([kappa, phi], "segment")
        delta = kappa * ds
        expected = 2.0 * math.tan(delta / 2.0) / ds
        k31, phi26 = ref.closed_form_configuration(*lengths, r)
        assert abs(k31 - expected) < 1e-10 * expected
        assert abs(wrap(phi26 - phi)) < 1e-9
        # the arc robot accepts them only with a loose inextensibility tolerance (chords are short)
        with pytest.raises(ValueError, match="lengths"):
            arc_robot.configuration(lengths, "segment")
        k_arc, phi_arc = arc_robot.configuration(lengths, "segment", tolerance=0.5)
        assert abs(k_arc - expected) < 1e-10 * expected
        assert abs(wrap(phi_arc - phi)) < 1e-9
        # and the disk robot inverts with δ = 2 atan(κ′ ds/2)
        k_disk, _ = disk_robot.configuration(lengths, "segment")
        assert abs(k_disk - 2.0 * math.atan(k31 * ds / 2.0) / ds) < 1e-10 * kappa


def test_arc_lengths_mean_is_backbone():
    """(20): for arcs with uniform holes the mean tendon length is ℓ; chords are shorter (E7)."""
    robot = make_robot()
    disk_robot = make_robot(None, DISKS)
    rng = np.random.default_rng(11)
    for q in admissible(rng, 30):
        lengths = robot.tendon_lengths(q, "segment").reshape(3, 3)
        assert np.allclose(lengths.mean(axis=1), LENGTHS, rtol=0, atol=1e-15)
        chords = disk_robot.tendon_lengths(q, "segment").reshape(3, 3)
        expected = [l * math.cos(q[2 * i] * l / DISKS[i] / 2.0) for i, l in enumerate(LENGTHS)]
        assert np.allclose(chords.mean(axis=1), expected, rtol=0, atol=1e-15)


def test_base_reference_sums_passages():
    """S10: a distal tendon's base length is its own-segment length plus its passages through
    the proximal segments, at its own hole radius and angle."""
    robot = make_robot(ANGLES["uneven3"])
    q = np.array([10.0, 0.3, 20.0, -1.0, 5.0, 2.5])
    base = robot.tendon_lengths(q, "base")
    own = robot.tendon_lengths(q, "segment")
    for i in range(3):
        for j, beta in enumerate(ANGLES["uneven3"]):
            prox = sum(LENGTHS[k] * (1 - RADII[i] * q[2 * k] * math.cos(q[2 * k + 1] - beta)) for k in range(i))
            assert abs(base[3 * i + j] - own[3 * i + j] - prox) < 1e-15


# ---------------------------------------------------------------------------------------------
# Batches equal loops bit for bit
# ---------------------------------------------------------------------------------------------
BATCH_ROBOT = make_robot(ANGLES["five"], DISKS)
Q_CALLS = {
    "tendon_lengths": lambda x, r: BATCH_ROBOT.tendon_lengths(x, r),
    "tendon_lengths_c": lambda x, r: BATCH_ROBOT.tendon_lengths(ref.to_curvature(x), r, coordinates="curvature"),
    "tendon_length_jacobian": lambda x, r: BATCH_ROBOT.tendon_length_jacobian(x, r),
}
L_CALLS = {
    "configuration": lambda x, r: BATCH_ROBOT.configuration(x, r),
    "configuration_c": lambda x, r: BATCH_ROBOT.configuration(x, r, coordinates="curvature"),
    "actuation_jacobian": lambda x, r: BATCH_ROBOT.actuation_jacobian(x, r),
    "tendon_jacobian": lambda x, r: BATCH_ROBOT.tendon_jacobian(x, 2, kind="spatial", reference=r),
}


@pytest.mark.parametrize("n", [4, 130])
@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("name", list(Q_CALLS) + list(L_CALLS))
def test_batches_equal_loops(n, reference, name):
    qs = admissible(np.random.default_rng(12 + n), n)
    qs[:, 0::2] = np.maximum(qs[:, 0::2], 0.5)
    if name in Q_CALLS:
        f, x = Q_CALLS[name], qs
    else:
        f, x = L_CALLS[name], BATCH_ROBOT.tendon_lengths(qs, reference)
    batch = f(x, reference)
    single = np.array([f(row, reference) for row in x])
    assert batch.shape == single.shape and batch.shape[0] == n
    assert np.array_equal(batch, single)


# ---------------------------------------------------------------------------------------------
# One reference for the whole package: base-referenced by default; hints for other readings
# ---------------------------------------------------------------------------------------------
def test_default_reference_is_base():
    """tendon_lengths, configuration and the Jacobians default to reference='base', the
    lengths IK, the planner and MuJoCo report."""
    robot = make_robot(ANGLES["uneven3"])
    q = np.array([4.0, 0.3, 6.0, -1.0, 5.0, 2.5])
    base = robot.tendon_lengths(q, "base")
    assert np.array_equal(robot.tendon_lengths(q), base)
    assert np.array_equal(robot.tendon_length_jacobian(q), robot.tendon_length_jacobian(q, "base"))
    assert np.array_equal(robot.configuration(base), robot.configuration(base, "base"))
    assert np.array_equal(robot.actuation_jacobian(base), robot.actuation_jacobian(base, "base"))
    assert np.array_equal(robot.tendon_jacobian(base), robot.tendon_jacobian(base, reference="base"))
    ik = robot.inverse_kinematics(robot.forward(q)[-1][:3, 3])
    assert ik.converged
    assert np.allclose(robot.configuration(ik.tendon_lengths), ik.q, rtol=0, atol=1e-9)


def test_wrong_reference_gets_a_hint():
    """Lengths refused under one reference but feasible under the other say so."""
    robot = make_robot(ANGLES["five"])
    q = np.array([4.0, 0.3, 6.0, -1.0, 5.0, 2.5])
    base, own = robot.tendon_lengths(q, "base"), robot.tendon_lengths(q, "segment")
    with pytest.raises(ValueError, match=r"base-referenced lengths.*pass reference='base'"):
        robot.configuration(base, "segment")
    with pytest.raises(ValueError, match=r"pass reference='segment'"):
        robot.configuration(own, "base")
    with pytest.raises(ValueError, match=r"pass reference='base'"):
        robot.actuation_jacobian(base, "segment")
    # lengths that fit neither reading get no reference hint
    bad = base.copy()
    bad[4] += 0.01
    with pytest.raises(ValueError, match="lengths") as e:
        robot.configuration(bad, "segment")
    assert "reference=" not in str(e.value)


def test_displacements_round_trip_and_sign():
    """tendon_displacements is base-referenced, zero when straight, negative when pulled in,
    and configuration_from_displacements inverts it (single and batched)."""
    for disks in (None, DISKS):
        robot = make_robot(ANGLES["uneven3"], disks)
        assert np.array_equal(robot.tendon_displacements(np.zeros(6)), np.zeros(9))
        assert np.allclose(robot.straight_tendon_lengths(), np.repeat(np.cumsum(LENGTHS), 3), rtol=0, atol=1e-15)
        rng = np.random.default_rng(21)
        qs = np.array(admissible(rng, 20))
        d = robot.tendon_displacements(qs)
        assert d.shape == (20, 9)
        assert np.allclose(d, robot.tendon_lengths(qs, "base") - robot.straight_tendon_lengths(), rtol=0, atol=0)
        back = robot.configuration_from_displacements(d)
        assert np.allclose(tdcr.to_curvature(back), tdcr.to_curvature(qs), rtol=0, atol=1e-8)
        for i, q in enumerate(qs):
            assert np.array_equal(robot.tendon_displacements(q), d[i])
            assert np.array_equal(robot.configuration_from_displacements(d[i]), back[i])
        qc = robot.configuration_from_displacements(d[0], coordinates="curvature")
        assert np.allclose(robot.tendon_displacements(qc, coordinates="curvature"), d[0], rtol=0, atol=1e-15)
    # bending segment 1 towards hole 1 (φ = β_1) pulls that tendon in
    robot = make_robot(ANGLES["uneven3"])
    d = robot.tendon_displacements([5.0, ANGLES["uneven3"][0], 0, 0, 0, 0])
    assert d[0] < 0 and d[0] == d.min()


def test_displacements_errors_name_the_argument():
    robot = make_robot()
    with pytest.raises(ValueError, match=r"displacements.*shape"):
        robot.configuration_from_displacements(np.zeros(4))
    with pytest.raises(ValueError, match=r"displacements.*finite"):
        robot.configuration_from_displacements([math.nan] + [0.0] * 8)
    with pytest.raises(TypeError, match="displacements"):
        robot.configuration_from_displacements(["a"] * 9)
    bad = np.zeros(9)
    bad[0] = 0.01
    with pytest.raises(ValueError, match=r"^displacements: infeasible"):
        robot.configuration_from_displacements(bad)


def test_displacements_passed_as_lengths_get_a_hint():
    robot = make_robot()
    q = np.array([4.0, 0.3, 6.0, -1.0, 5.0, 2.5])
    d = robot.tendon_displacements(q)
    for reference in ("base", "segment"):
        with pytest.raises(ValueError, match=r"displacements.*configuration_from_displacements"):
            robot.configuration(d, reference)
    # all positive but tiny (a slack robot's pay-out): still a hint
    with pytest.raises(ValueError, match="configuration_from_displacements"):
        robot.configuration(np.abs(d) + 1e-4)


def test_chord_lengths_on_an_arc_robot_suggest_disks():
    """MuJoCo's (disk-chord) lengths refused by the continuous-arc law point to
    Segment(disks=n) or tolerance=, not to an errata id."""
    n, ell, r = 10, 0.2, 0.015
    disk_robot = tdcr.Robot.uniform(2, ell, r, disks=n)
    arc_robot = tdcr.Robot.uniform(2, ell, r)
    q = np.array([6.0, 0.4, 4.0, -2.0])
    chords = disk_robot.tendon_lengths(q)
    with pytest.raises(ValueError, match=r"Segment\(disks=n\).*tolerance=") as e:
        arc_robot.configuration(chords)
    assert "ERRATA S8" not in str(e.value)
    assert np.allclose(disk_robot.configuration(chords), q, rtol=0, atol=1e-9)
    # longer-than-arc lengths (an extensible reading) do not get the chord hint
    with pytest.raises(ValueError) as e:
        arc_robot.configuration(arc_robot.tendon_lengths(q) * 1.01)
    assert "disks=n" not in str(e.value)
