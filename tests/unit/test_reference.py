"""Self-consistency of the pure-numpy reference (tests/oracles/reference.py) against independent checks:
a generic matrix exponential, the paper's closed forms (14), (15), integration of the backbone
ODE, central finite differences and the geometry of the disk chain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _kin_util import (
    CONVENTIONS,
    COORDINATES,
    DISKS,
    KINDS,
    LENGTHS,
    RADII,
    fd_jacobians,
    fd_vector_jacobian,
    q_diff,
    random_configurations,
    rel_err,
    special_thetas,
)
from oracles import reference as ref


def expm_taylor(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a long Taylor series (independent of the
    closed forms under test)."""
    norm = np.max(np.sum(np.abs(a), axis=1))
    k = max(0, math.ceil(math.log2(norm / 0.25)) if norm > 0.25 else 0)
    x = a / 2.0**k
    out, term = np.eye(a.shape[0]), np.eye(a.shape[0])
    for n in range(1, 30):
        term = term @ x / n
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


def wedge(xi) -> np.ndarray:
    v, w = xi[:3], xi[3:]
    x = np.zeros((4, 4))
    x[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    x[:3, 3] = v
    return x


def test_se3_exp_matches_series_expm():
    rng = np.random.default_rng(10)
    for _ in range(200):
        xi = rng.normal(size=6) * rng.choice([1e-9, 1e-3, 0.3, 1.0, 3.0, 6.0])
        assert np.allclose(ref.se3_exp(xi), expm_taylor(wedge(xi)), rtol=0, atol=1e-13)
    assert np.array_equal(ref.se3_exp(np.zeros(6)), np.eye(4))


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_segment_transform_matches_closed_forms(convention):
    rng = np.random.default_rng(11)
    ell = 0.2
    for _ in range(200):
        kappa = rng.uniform(0.5, 40.0) * rng.choice([-1, 1])
        phi = rng.uniform(-4, 4)
        t = kappa * ell
        c, s = math.cos(phi), math.sin(phi)
        rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        ry = np.array([[math.cos(t), 0, math.sin(t)], [0, 1, 0], [-math.sin(t), 0, math.cos(t)]])
        r = rz @ ry if convention == "paper" else rz @ ry @ rz.T  # eq (14) / E17
        p = np.array([c * (1 - math.cos(t)), s * (1 - math.cos(t)), math.sin(t)]) / kappa  # eq (15)
        tr = ref.segment_transform(ell, kappa, phi, convention)
        assert np.allclose(tr[:3, :3], r, atol=1e-14)
        assert np.allclose(tr[:3, 3], p, atol=1e-14)
        # the same segment given in curvature coordinates
        kx, ky = kappa * c, kappa * s
        tc = ref.segment_transform(ell, kx, ky, convention, "curvature")
        if convention == "torsion_free":
            assert np.allclose(tc, tr, atol=1e-14)
        else:  # |κ|, atan2: differs from signed κ by the roll Rz(π) when κ < 0 (S9)
            assert np.allclose(tc[:3, 3], tr[:3, 3], atol=1e-14)


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_small_curvature_is_accurate(convention):
    """At tiny κ the robust forms (E3) agree with the Taylor expansion of (15)."""
    ell = 0.2
    for t in [0.0, 1e-12, 1e-9, 1e-6, -1e-8]:
        kappa = t / ell
        tr = ref.segment_transform(ell, kappa, 0.3, convention)
        px = ell * (t / 2 - t**3 / 24)
        pz = ell * (1 - t**2 / 6)
        assert abs(tr[0, 3] - math.cos(0.3) * px) <= 1e-16 + 1e-15 * abs(px)
        assert abs(tr[2, 3] - pz) <= 1e-16
        assert np.all(np.isfinite(tr))


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_forward_matches_backbone_ode(convention, coordinates):
    rng = np.random.default_rng(12)
    n = 1000  # RK4 error ~ (κℓ/n)^4: below 1e-10 here
    for q in random_configurations(rng, LENGTHS, 5, special_fraction=0.3):
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)
        frames = ref.forward(LENGTHS, qq, convention, coordinates)
        ode, points = ref.integrate_backbone(LENGTHS, qq, convention, coordinates, steps_per_segment=n)
        assert np.max(np.abs(frames - ode)) < 1e-9
        assert points.shape == (3 * n + 1, 3)
        assert np.allclose(points[n::n], frames[1:, :3, 3], rtol=0, atol=1e-9)


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("coordinates", COORDINATES)
def test_jacobian_matches_finite_differences(convention, coordinates):
    rng = np.random.default_rng(13)
    qs = random_configurations(rng, LENGTHS, 25, special_fraction=0.4)
    for q in qs:
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)
        if convention == "paper" and coordinates == "curvature":
            if np.min(np.abs(q[0::2])) < 1.0:  # not differentiable at κ = 0 (E17.2)
                continue
        for point in (1, 2, 3):
            fd = fd_jacobians(lambda x, point=point: ref.forward(LENGTHS, x, convention, coordinates)[point], qq)
            for kind in KINDS:
                j = ref.jacobian(LENGTHS, qq, point, kind, convention, coordinates)
                assert rel_err(j, fd[kind]) < 1e-7, (kind, point, q)
        s = rng.uniform(0, sum(LENGTHS))
        fd = fd_jacobians(lambda x, s=s: ref.frame_at(LENGTHS, x, s, convention, coordinates), qq)
        for kind in KINDS:
            j = ref.jacobian(LENGTHS, qq, None, kind, convention, coordinates, s=s)
            assert rel_err(j, fd[kind]) < 1e-7, (kind, s, q)


def test_jacobian_coordinates_agree_by_chain_rule():
    """Torsion-free: ∂/∂κ = c ∂/∂κx + s ∂/∂κy and ∂/∂φ = −κy ∂/∂κx + κx ∂/∂κy, relating the two
    independent derivative routes of the reference."""
    rng = np.random.default_rng(14)
    for q in random_configurations(rng, LENGTHS, 30):
        qc = ref.to_curvature(q)
        for kind in KINDS:
            jk = ref.jacobian(LENGTHS, q, None, kind)
            jc = ref.jacobian(LENGTHS, qc, None, kind, coordinates="curvature")
            chain = np.zeros((6, 6))
            for i in range(3):
                k, phi = q[2 * i], q[2 * i + 1]
                c, s = math.cos(phi), math.sin(phi)
                chain[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = [[c, -k * s], [s, k * c]]
            assert np.allclose(jk, jc @ chain, rtol=0, atol=1e-13)


def test_special_functions_continuous_across_series_cutoff():
    for t in [2.0 - 1e-12, 2.0, 2.0 + 1e-12, 1.0, 0.2]:
        a = ref._t_minus_sin_over_t3(t)
        b = (t - math.sin(t)) / t**3
        assert abs(a - b) <= 1e-13 * abs(b) / max(t, 1e-3) ** 2
    assert ref._t_minus_sin_over_t3(0.0) == 1.0 / 6.0
    assert ref._dsinc_over_t(0.0) == -1.0 / 3.0
    assert ref._dcosc2_over_t(0.0) == -1.0 / 12.0


def test_tendon_arc_law_matches_path_length():
    """The arc law (19) equals the length of the hole's path through the torsion-free frames."""
    rng = np.random.default_rng(15)
    ell = (0.2,)
    for _ in range(10):
        q = np.array([rng.uniform(0, 40), rng.uniform(-math.pi, math.pi)])
        r, beta = 0.015, rng.uniform(0, 2 * math.pi)
        hole = np.array([r * math.cos(beta), r * math.sin(beta), 0.0, 1.0])

        def polyline(n, q=q, hole=hole):
            pts = np.array([(ref.frame_at(ell, q, s) @ hole)[:3] for s in np.linspace(0, ell[0], n + 1)])
            return np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))

        path = (4.0 * polyline(800) - polyline(400)) / 3.0  # Richardson: chord error is O(1/n²)
        law = ref.tendon_lengths(ell, r, [beta], q)[0]
        assert abs(path - law) < 1e-8


def test_disk_law_matches_chord_geometry():
    """E7: n·ds·cos(δ/2) − 2nR·sin(δ/2)·cos(β − φ) is the sum of straight chords between the
    holes of consecutive disks of the chain."""
    rng = np.random.default_rng(16)
    angles = ref.DEFAULT_TENDON_ANGLES
    for _ in range(20):
        q = random_configurations(rng, LENGTHS, 1, special_fraction=0.2, theta_max=3.0)[0]
        frames = ref.disk_frames(LENGTHS, q, DISKS)
        lengths = ref.tendon_lengths(LENGTHS, RADII, None, q, "base", disks=DISKS)
        starts = np.concatenate([[0], np.cumsum(DISKS)])
        for i in range(3):
            for j, beta in enumerate(angles):
                hole = np.array([RADII[i] * math.cos(beta), RADII[i] * math.sin(beta), 0.0, 1.0])
                pts = np.array([(f @ hole)[:3] for f in frames[: starts[i + 1] + 1]])
                chords = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
                assert abs(chords - lengths[3 * i + j]) < 1e-13


@pytest.mark.parametrize("disks", [None, DISKS])
@pytest.mark.parametrize("angles", [None, [0.1, 1.0, 2.5, 3.9, 5.0], [0.3, 2.0, 4.4]])
@pytest.mark.parametrize("reference", ["segment", "base"])
def test_configuration_round_trip(disks, angles, reference):
    rng = np.random.default_rng(17)
    for q in random_configurations(rng, LENGTHS, 20, special_fraction=0.2, signed=False, theta_max=2.5):
        q[0::2] = np.minimum(q[0::2], 40.0)  # κR < 1 for every tendon
        lengths = ref.tendon_lengths(LENGTHS, RADII, angles, q, reference, disks=disks)
        back = ref.configuration(LENGTHS, RADII, lengths, reference, tendon_angles=angles, disks=disks)
        d = q_diff(back, q)
        d[1::2] *= q[0::2]  # φ is undefined at κ = 0
        assert np.max(np.abs(d)) < 1e-8


def test_configuration_closed_form_agrees_with_fit():
    """(26)+(31) for the default holes and the least-squares fit for the same holes listed in
    another order give the same configuration."""
    rng = np.random.default_rng(18)
    order = [2, 0, 1]
    permuted = [ref.DEFAULT_TENDON_ANGLES[k] for k in order]
    for q in random_configurations(rng, LENGTHS, 20, signed=False, theta_max=2.5):
        lengths = ref.tendon_lengths(LENGTHS, RADII, None, q)
        perm = np.concatenate([lengths[3 * i : 3 * i + 3][order] for i in range(3)])
        a = ref.configuration(LENGTHS, RADII, lengths)
        b = ref.configuration(LENGTHS, RADII, perm, tendon_angles=permuted)
        assert np.allclose(ref.to_curvature(a), ref.to_curvature(b), rtol=0, atol=1e-9)


def test_configuration_rejects_extension():
    lengths = ref.tendon_lengths(LENGTHS, RADII, None, [5.0, 1.0, 3.0, -1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="inextensib"):
        ref.configuration(LENGTHS, RADII, 1.01 * lengths)


@pytest.mark.parametrize("coordinates", COORDINATES)
@pytest.mark.parametrize("disks", [None, DISKS])
@pytest.mark.parametrize("reference", ["segment", "base"])
def test_tendon_length_jacobian_matches_fd(coordinates, disks, reference):
    rng = np.random.default_rng(19)
    for q in random_configurations(rng, LENGTHS, 15, theta_max=2.5):
        qq = q if coordinates == "kappa_phi" else ref.to_curvature(q)

        def fun(x):
            return ref.tendon_lengths(LENGTHS, RADII, None, x, reference, coordinates, disks)

        j = ref.tendon_length_jacobian(LENGTHS, RADII, None, qq, reference, coordinates, disks)
        assert rel_err(j, fd_vector_jacobian(fun, qq)) < 1e-7


def test_conversions_round_trip():
    rng = np.random.default_rng(20)
    q = random_configurations(rng, LENGTHS, 50, signed=False)
    back = ref.to_kappa_phi(ref.to_curvature(q))
    assert np.all(back[:, 0::2] >= 0)
    assert np.all((back[:, 1::2] > -math.pi) & (back[:, 1::2] <= math.pi))
    assert np.allclose(ref.to_curvature(back), ref.to_curvature(q), atol=1e-14)
    assert np.array_equal(ref.to_kappa_phi(np.zeros(4)), np.zeros(4))


def test_special_thetas_are_finite_everywhere():
    for t in special_thetas():
        for conv in CONVENTIONS:
            q = [t / 0.2, 0.4]
            assert np.all(np.isfinite(ref.forward([0.2], q, conv)))
            assert np.all(np.isfinite(ref.jacobian([0.2], q, None, "body", conv)))
