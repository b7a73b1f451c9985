"""Singular and edge configurations (ERRATA B: S1, S2, S5, S6, S9; E3, E4, E13): every result
is finite, and every Jacobian matches central finite differences to 1e-7 relative.

Configurations: κ = 0 exactly and κ = ±1e-300; bend angles θ = κℓ = π, 2π, 3π, 4π + 0.5,
−2π; all segments straight; l2 = l3 (φ = ±π/2) and three equal tendon lengths; robots with a
segment of 1e-6 m next to one of 10 m, in both orders, in both frame conventions and both
coordinate systems.

Finite differences. The step of every κ (or κx, κy) is η/ℓ_i, so that every segment's bend
angle moves by η = 1e-5 rad whatever its length, and φ moves by η. A plain difference of the
tip frame cannot resolve a 1e-6 m segment behind a 10 m one (its effect, ~1e-17 m per step,
is below the rounding of a 10 m position). So the differences are taken on the sub-chain
from segment j to the point, T = T_{j−1}(q_1…q_{j−1})·T_sub(q_j…q_k) (eq 16), and
transported to the base frame: the hybrid column is [R_{j−1} ∂p_sub; R_{j−1} ω_sub]; spatial
and body columns follow from it. The comparison is per column: |J − J_fd| ≤ 1e-7·max|J_col|
plus the differences' own rounding bound, 8·eps·max|f|/h.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import tdcr

EPS = np.finfo(float).eps
ETA = 1e-5
RTOL = 1e-7
KINDS = ("hybrid", "spatial", "body")

#: bend angles t = κℓ of one segment (κ = t/ℓ); "+tiny"/"-tiny" are κ = ±1e-300 exactly.
BENDS = {
    "zero": 0.0,
    "+tiny": "+1e-300",
    "-tiny": "-1e-300",
    "pi": math.pi,
    "2pi": 2 * math.pi,
    "3pi": 3 * math.pi,
    "4pi+": 4 * math.pi + 0.5,
    "-2pi": -2 * math.pi,
    "generic": 1.3,
}


def segs(kind: str):
    return {
        "standard": [tdcr.Segment(0.2, 0.015), tdcr.Segment(0.2, 0.015), tdcr.Segment(0.2, 0.015)],
        "tiny_then_long": [tdcr.Segment(1e-6, 1e-9), tdcr.Segment(10.0, 0.05)],
        "long_then_tiny": [tdcr.Segment(10.0, 0.05), tdcr.Segment(1e-6, 1e-9)],
        "mixed3": [tdcr.Segment(0.2, 0.015), tdcr.Segment(1e-6, 1e-9), tdcr.Segment(10.0, 0.05)],
    }[kind]


ROBOT_KINDS = ("standard", "tiny_then_long", "long_then_tiny", "mixed3")


def robot_of(kind: str, convention: str = "torsion_free") -> tdcr.Robot:
    return tdcr.Robot(segs(kind), convention=convention)


def kappa_of(bend, length: float) -> float:
    if isinstance(bend, str):
        return float(bend)  # an exact curvature, not a bend angle
    return bend / length


def config(robot: tdcr.Robot, bends, phis) -> np.ndarray:
    q = []
    for s, b, p in zip(robot.segments, bends, phis):
        q += [kappa_of(b, s.length), p]
    return np.array(q)


def cases(robot: tdcr.Robot):
    """(name, q) in kappa_phi: each special bend in every segment (others generic), all
    straight, all tiny, all at 2π."""
    m = robot.n_segments
    phis = [0.7, -2.0, 3.0][:m]
    out = [
        ("all_straight", config(robot, [0.0] * m, phis)),
        ("all_straight_phi0", np.zeros(2 * m)),
        ("all_tiny", config(robot, ["+1e-300"] * m, phis)),
        ("all_2pi", config(robot, [2 * math.pi] * m, phis)),
    ]
    for i in range(m):
        for name, b in BENDS.items():
            bends = [BENDS["generic"]] * m
            bends[i] = b
            out.append((f"seg{i + 1}_{name}", config(robot, bends, phis)))
    return out


def curvature_ok(robot, q, coordinates):
    """The paper frame is not differentiable in curvature coordinates at κ = 0 (E17.2); near
    it the derivative grows like 1/κ: skip those."""
    return not (coordinates == "curvature" and robot.convention == "paper" and np.any(np.abs(q[0::2]) < 1e-3))


# ---------------------------------------------------------------------------------------------
# Finite differences on sub-chains
# ---------------------------------------------------------------------------------------------
def vee3(m):
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def steps(robot, coordinates):
    h = []
    for s in robot.segments:
        h += [ETA / s.length, ETA / s.length if coordinates == "curvature" else ETA]
    return np.array(h)


def locate(robot, point, s):
    """(k, s_k): the point lies in segment k (1-based) at arc length s_k from its start, or
    at the end of segment k (s_k None). k = 0: the base."""
    lengths = [seg.length for seg in robot.segments]
    if s is None:
        return (robot.n_segments if point is None else point), None
    start = 0.0
    for k, ell in enumerate(lengths, start=1):
        if s <= start + ell or k == len(lengths):
            return (0, None) if s == 0 else (k, s - start)
        start += ell
    raise AssertionError


def fd_jacobian(robot, q, coordinates, point=None, s=None):
    """(J_fd (6 × 2m) of each kind, rounding floor per column) by sub-chain differences."""
    m = robot.n_segments
    k, s_k = locate(robot, point, s)
    frames = robot.forward(q, coordinates=coordinates)
    target = frames[k] if s is None else robot.frame_at(q, s, coordinates=coordinates)
    h = steps(robot, coordinates)
    hyb = np.zeros((6, 2 * m))
    floor = np.zeros(2 * m)
    start = np.concatenate([[0.0], np.cumsum([seg.length for seg in robot.segments])])
    for j in range(1, k + 1):
        sub = tdcr.Robot(list(robot.segments[j - 1 : k]), convention=robot.convention)
        qs = np.array(q[2 * (j - 1) : 2 * k], dtype=float)
        rb = frames[j - 1][:3, :3]

        def f(x, sub=sub, j=j):
            if s_k is None:
                return sub.forward(x, coordinates=coordinates)[-1]
            return sub.frame_at(x, min(s - start[j - 1], sub.total_length), coordinates=coordinates)

        t0 = f(qs)
        scale = max(1.0, float(np.max(np.abs(t0[:3, 3]))))
        for c in range(2):
            col = 2 * (j - 1) + c
            e = np.zeros_like(qs)
            e[c] = h[col]
            d = (f(qs + e) - f(qs - e)) / (2 * h[col])
            hyb[:3, col] = rb @ d[:3, 3]
            hyb[3:, col] = rb @ vee3(d[:3, :3] @ t0[:3, :3].T)
            floor[col] = 8 * EPS * scale / h[col]
    p, r = target[:3, 3], target[:3, :3]
    spatial = hyb.copy()
    spatial[:3] = hyb[:3] - np.cross(hyb[3:].T, p).T
    body = np.vstack([r.T @ hyb[:3], r.T @ hyb[3:]])
    return {"hybrid": hyb, "spatial": spatial, "body": body}, floor


def assert_columns_match(j, fd, floor, what):
    assert np.all(np.isfinite(j)), what
    for c in range(j.shape[1]):
        scale = max(float(np.max(np.abs(j[:, c]))), float(np.max(np.abs(fd[:, c]))))
        err = float(np.max(np.abs(j[:, c] - fd[:, c])))
        assert err <= RTOL * scale + floor[c], f"{what}, column {c}: error {err:.3e}, scale {scale:.3e}"


# ---------------------------------------------------------------------------------------------
# Kinematics
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("coordinates", ["kappa_phi", "curvature"])
@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
@pytest.mark.parametrize("kind", ROBOT_KINDS)
def test_all_results_finite(kind, convention, coordinates):
    robot = robot_of(kind, convention)
    m = robot.n_segments
    for name, q in cases(robot):
        x = q if coordinates == "kappa_phi" else tdcr.to_curvature(q)
        what = f"{kind}/{convention}/{coordinates}/{name}"
        assert np.all(np.isfinite(x)), what
        frames = robot.forward(x, coordinates=coordinates)
        assert np.all(np.isfinite(frames)), what
        r = frames[:, :3, :3]
        assert np.allclose(np.einsum("kji,kjl->kil", r, r), np.eye(3), atol=1e-12), what
        assert np.all(np.isfinite(robot.backbone(x, 9, coordinates=coordinates))), what
        for s in np.linspace(0, robot.total_length, 7):
            assert np.all(np.isfinite(robot.frame_at(x, s, coordinates=coordinates))), what
        if not curvature_ok(robot, q, coordinates):
            continue
        for kind_ in KINDS:
            for point in range(m + 1):
                assert np.all(np.isfinite(robot.jacobian(x, point, kind=kind_, coordinates=coordinates))), what
        assert np.all(np.isfinite(tdcr.to_kappa_phi(tdcr.to_curvature(q))))
        if convention == "torsion_free":
            man = tdcr.manipulability(robot, x, coordinates=coordinates)
            assert math.isfinite(man.yoshikawa) and man.yoshikawa >= 0, what
            assert man.condition >= 1 or math.isinf(man.condition), what


@pytest.mark.parametrize("coordinates", ["kappa_phi", "curvature"])
@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
@pytest.mark.parametrize("kind", ROBOT_KINDS)
def test_jacobians_match_finite_differences(kind, convention, coordinates):
    robot = robot_of(kind, convention)
    m = robot.n_segments
    checked = 0
    for name, q in cases(robot):
        if not curvature_ok(robot, q, coordinates):
            continue
        x = q if coordinates == "kappa_phi" else np.asarray(tdcr.to_curvature(q))
        points = [(p, None) for p in range(1, m + 1)]
        total = robot.total_length
        points += [(None, s) for s in (0.37 * total, 0.999 * total)]
        lengths = [seg.length for seg in robot.segments]
        points += [(None, float(np.sum(lengths[:1])) * 0.5)]  # inside segment 1
        for point, s in points:
            fd, floor = fd_jacobian(robot, x, coordinates, point, s)
            for kind_ in KINDS:
                j = robot.jacobian(x, point, s=s, kind=kind_, coordinates=coordinates)
                assert_columns_match(
                    j, fd[kind_], floor, f"{kind}/{convention}/{coordinates}/{name}/{kind_}/point={point}/s={s}"
                )
                checked += 1
    assert checked > 0


def test_straight_arm_jacobian_rank():
    """S1, S6: at the straight arm the tip position Jacobian has rank 1 per segment column
    pair in (κ, φ) (the φ columns vanish) and rank 2 overall in curvature coordinates."""
    robot = robot_of("standard")
    j = robot.jacobian(np.zeros(6))
    assert np.all(j[:, 1::2] == 0)
    jc = robot.jacobian(np.zeros(6), coordinates="curvature")
    assert np.linalg.matrix_rank(jc[:3], tol=1e-12) == 2
    assert np.all(jc[2] == 0)  # z is not reachable to first order


def test_kappa_sign_and_tiny_kappa_continuity():
    """S9: T(−κ, φ + π) = T(κ, φ) (torsion-free); κ = ±1e-300 differs from the straight
    frame by O(1e-300) only."""
    for kind in ROBOT_KINDS:
        robot = robot_of(kind)
        m = robot.n_segments
        q = config(robot, [1.3] * m, [0.7, -2.0, 3.0][:m])
        neg = q.copy()
        neg[0::2] *= -1
        neg[1::2] += math.pi
        assert np.allclose(robot.forward(neg), robot.forward(q), rtol=0, atol=1e-12 * robot.total_length)
        tiny = config(robot, ["+1e-300"] * m, [0.7, -2.0, 3.0][:m])
        assert np.allclose(robot.forward(tiny), robot.forward(np.zeros(2 * m)), rtol=0, atol=1e-290)


# ---------------------------------------------------------------------------------------------
# Tendons: l2 = l3, equal lengths, special bends
# ---------------------------------------------------------------------------------------------
def limits(robot) -> np.ndarray:
    """Largest |κ| of each segment: κR < 1 for every tendon through it (S4, S10) and δ < π
    between disks (S5)."""
    out = []
    for i, seg in enumerate(robot.segments):
        k = 1.0 / max(s.tendon_radius for s in robot.segments[i:])
        if seg.disks:
            k = min(k, math.pi * seg.disks / seg.length)
        out.append(k)
    return np.array(out)


def tendon_cases(robot):
    """(name, q) with every segment inside its limits: straight (all tendon lengths of a
    segment equal), κ = ±1e-300, l2 = l3 (φ = ±π/2 with the default holes, E4, S2) at half
    the limit, and t = π, 2π where admissible."""
    m = robot.n_segments
    lim = limits(robot)
    half = np.column_stack([0.5 * lim, np.zeros(m)])
    out = [
        ("straight", np.zeros(2 * m)),
        ("tiny", config(robot, ["+1e-300"] * m, [0.3] * m)),
        ("-tiny", config(robot, ["-1e-300"] * m, [0.3] * m)),
    ]
    for phi in (math.pi / 2, -math.pi / 2):
        q = half.copy()
        q[:, 1] = phi
        out.append((f"l2=l3,phi={phi:+.2f}", q.ravel()))
    for t in (math.pi, 2 * math.pi):
        q = config(robot, [t] * m, [0.4] * m)
        if np.all(np.abs(q[0::2]) < 0.9 * lim):
            out.append((f"t={t:.2f}", q))
    return out


TENDON_ROBOTS = {
    "standard": lambda: robot_of("standard"),
    "mixed": lambda: robot_of("tiny_then_long"),
    "mixed_reversed": lambda: robot_of("long_then_tiny"),
    "disks": lambda: tdcr.Robot.uniform(2, 0.2, 0.015, disks=8),
}


@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("coordinates", ["kappa_phi", "curvature"])
@pytest.mark.parametrize("name", list(TENDON_ROBOTS))
def test_tendon_length_jacobian_matches_fd(name, coordinates, reference):
    robot = TENDON_ROBOTS[name]()
    # the steps must stay inside κR < 1: at most 1e-3 of each segment's limit
    h = np.minimum(steps(robot, coordinates), 1e-3 * np.repeat(limits(robot), 2))
    for case, q in tendon_cases(robot):
        x = q if coordinates == "kappa_phi" else np.asarray(tdcr.to_curvature(q))
        l0 = robot.tendon_lengths(x, reference, coordinates=coordinates)
        j = robot.tendon_length_jacobian(x, reference, coordinates=coordinates)
        assert np.all(np.isfinite(l0)) and np.all(np.isfinite(j))
        fd = np.zeros_like(j)
        floor = np.zeros(j.shape[1])
        for c in range(j.shape[1]):
            e = np.zeros_like(x)
            e[c] = h[c]
            fd[:, c] = (
                robot.tendon_lengths(x + e, reference, coordinates=coordinates)
                - robot.tendon_lengths(x - e, reference, coordinates=coordinates)
            ) / (2 * h[c])
            floor[c] = 8 * EPS * float(np.max(np.abs(l0))) / h[c]
        assert_columns_match(j, fd, floor, f"{name}/{coordinates}/{reference}/{case}")


@pytest.mark.parametrize("reference", ["segment", "base"])
@pytest.mark.parametrize("name", list(TENDON_ROBOTS))
def test_configuration_round_trip_and_actuation_jacobian(name, reference):
    """configuration(tendon_lengths(q)) = q at l2 = l3, at equal lengths (κ = 0, φ = 0 by
    E4) and at t = π, 2π; actuation_jacobian (curvature coordinates, finite at κ = 0) matches
    finite differences of configuration and inverts tendon_length_jacobian on admissible
    velocities (E13)."""
    robot = TENDON_ROBOTS[name]()
    m = robot.n_segments
    for case, q in tendon_cases(robot):
        lengths = robot.tendon_lengths(q, reference)
        qc = robot.configuration(lengths, reference, coordinates="curvature")
        want = np.asarray(tdcr.to_curvature(q))
        # κ = Δl/(Rℓ): the rounding of the lengths, eps·|l|, becomes eps·|l|/(R_i·ℓ_i) (C5)
        tol = [64 * EPS * float(np.max(np.abs(lengths))) / (s.tendon_radius * s.length) for s in robot.segments]
        assert np.all(np.abs(qc - want) <= np.repeat(tol, 2)), (case, qc, want)
        if case == "straight":
            qk = robot.configuration(lengths, reference)
            assert np.array_equal(qk, np.zeros(2 * m)), qk  # κ = 0 and φ = 0 exactly (E4)
            l = robot.tendon_lengths(np.zeros(2 * m), reference)
            start = 0
            for s in robot.segments:  # equal lengths within each segment's set of tendons
                own = l[start : start + s.n_tendons]
                assert np.all(own == own[0])
                start += s.n_tendons
        ja = robot.actuation_jacobian(lengths, reference, coordinates="curvature", tolerance=1e-2)
        assert np.all(np.isfinite(ja)), case
        jl = robot.tendon_length_jacobian(want, reference, coordinates="curvature")
        assert np.allclose(ja @ jl, np.eye(2 * m), rtol=0, atol=1e-8), case
        # finite differences of configuration; steps relative to each tendon's segment scale
        fd = np.zeros_like(ja)
        floor = np.zeros(ja.shape[1])
        tendon_seg = np.repeat(np.arange(m), [s.n_tendons for s in robot.segments])
        for c in range(len(lengths)):
            seg = robot.segments[tendon_seg[c]]
            hc = 1e-6 * seg.length
            e = np.zeros_like(lengths)
            e[c] = hc
            fd[:, c] = (
                robot.configuration(lengths + e, reference, coordinates="curvature", tolerance=1e-2)
                - robot.configuration(lengths - e, reference, coordinates="curvature", tolerance=1e-2)
            ) / (2 * hc)
            # the rounding of the lengths (eps·|l|: 10 m for a base-referenced tendon behind a
            # 10 m segment) amplified by the configuration's sensitivity (the largest row sum)
            floor[c] = 8 * EPS * float(np.max(np.abs(lengths))) * float(np.max(np.sum(np.abs(ja), axis=1))) / hc
        assert_columns_match(ja, fd, floor, f"{name}/{reference}/{case}")


@pytest.mark.parametrize("reference", ["segment", "base"])
def test_tendon_jacobian_at_l2_equals_l3_and_straight(reference):
    """tendon_jacobian = jacobian(configuration(l)) @ actuation_jacobian, finite at l2 = l3
    (kappa_phi) and at the straight robot (ValueError in kappa_phi by design, so the check
    uses the curvature-coordinate product)."""
    robot = robot_of("standard")
    for case, q in tendon_cases(robot):
        lengths = robot.tendon_lengths(q, reference)
        if case.startswith("l2=l3"):
            tj = robot.tendon_jacobian(lengths, reference=reference)
            qk = robot.configuration(lengths, reference)
            ja = robot.actuation_jacobian(lengths, reference)
            assert np.all(np.isfinite(tj))
            assert np.allclose(tj, robot.jacobian(qk) @ ja, rtol=1e-9, atol=1e-12)
        qc = robot.configuration(lengths, reference, coordinates="curvature")
        prod = robot.jacobian(qc, coordinates="curvature") @ robot.actuation_jacobian(
            lengths, reference, coordinates="curvature"
        )
        assert np.all(np.isfinite(prod)), case


def test_actuation_jacobian_kappa_phi_refuses_straight_with_named_error():
    robot = robot_of("standard")
    with pytest.raises(ValueError, match="lengths"):
        robot.actuation_jacobian(robot.tendon_lengths(np.zeros(6)), "segment")


# ---------------------------------------------------------------------------------------------
# IK, manipulability, DCM at the singular configurations
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ROBOT_KINDS)
def test_ik_from_and_to_singular_configurations(kind):
    """The straight start (S6) and targets on the full-reach boundary (S7): IK converges
    where reachable and reports the true error."""
    robot = robot_of(kind)
    for name, q in cases(robot):
        if not np.all(np.abs(q[0::2]) < 0.9 * limits(robot)):
            continue
        target = robot.forward(q)[-1, :3, 3]
        res = robot.inverse_kinematics(target, tol=1e-9 * robot.total_length, max_iterations=60, restarts=4)
        assert np.all(np.isfinite(res.q)) and math.isfinite(res.position_error)
        err = np.linalg.norm(robot.forward(res.q)[-1, :3, 3] - target)
        assert abs(err - res.position_error) <= 1e-12 * robot.total_length
        if name.startswith("all_straight") or name == "all_tiny":
            assert res.converged, (name, res)  # the straight start is the answer


@pytest.mark.parametrize("kind", ROBOT_KINDS)
def test_dcm_step_at_singular_configurations(kind):
    """With damping > 0 the DCM step is finite at the straight arm, κ = ±1e-300 and t = 2π;
    with damping = 0 a rank-deficient tip Jacobian is a ValueError naming damping (E15, S6)."""
    robot = robot_of(kind)
    m = robot.n_segments
    v = np.array([0.01, -0.02, -0.005]) * robot.total_length
    for name, q in cases(robot):
        for coordinates in ("kappa_phi", "curvature"):
            x = q if coordinates == "kappa_phi" else np.asarray(tdcr.to_curvature(q))
            out = tdcr.dcm_step(robot, x, v, damping=1e-4 * robot.total_length, coordinates=coordinates)
            assert np.all(np.isfinite(out)), (name, coordinates)
            if m > 1:
                out = tdcr.dcm_step(
                    robot,
                    x,
                    v,
                    points=[1],
                    point_velocities=[[0.0, 0.01, 0.0]],
                    damping=1e-4 * robot.total_length,
                    method="task_priority",
                    coordinates=coordinates,
                )
                assert np.all(np.isfinite(out)), (name, coordinates)
        if name.startswith("all_straight"):
            with pytest.raises(ValueError, match="damping"):
                tdcr.dcm_step(robot, q, v, damping=0.0)
