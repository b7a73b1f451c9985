"""A pure-numpy reference implementation of the piecewise-constant-curvature (PCC) model.

This module is written independently of the Rust core. It is deliberately plain: small
functions, explicit 4 × 4 homogeneous matrices, Python loops over segments. It serves as

* a second method in the test suite (the core must agree with it to ~1e-12), a test oracle
  that is not part of the package (``from oracles import reference`` in tests/; the
  benchmarks' numpy peer is ``benchmarks/numpy_pcc.py``).

It is *not* fast and it validates its inputs only lightly (``ValueError`` for wrong shapes and
unknown options). Use :class:`tdcr.Robot` in applications.

Model (paper §II–III, as corrected by the project's ERRATA)
-----------------------------------------------------------
Units are SI throughout: lengths in m, curvatures in 1/m, angles in rad.

A segment i has an inextensible backbone of arc length ℓ_i and a configuration
(κ_i, φ_i) ("kappa_phi" coordinates) or (κx_i, κy_i) = (κ_i cos φ_i, κ_i sin φ_i)
("curvature" coordinates, ERRATA D1). q stacks the pairs of all m segments: q has shape (2m,).

Segment transforms (ERRATA E17, C.2):

* ``"paper"``: eq (5), T = exp(ξ̂_rot φ)·exp(ξ̂_inp ℓ) with ξ_rot = [0; e3] and
  ξ_inp = [e3; κ e2] (twists ordered [v; ω]); T = [Rz(φ)Ry(κℓ), p].
* ``"torsion_free"`` (default): the parallel-transported disk frame
  T = exp(ℓ·[e3; u]^) with u = (−κ sin φ, κ cos φ, 0) = (−κy, κx, 0); T = [Rz(φ)Ry(κℓ)Rz(−φ), p].

Both have p = [cos φ (1 − cos t)/κ, sin φ (1 − cos t)/κ, sin t/κ], t = κℓ, evaluated in the
robust forms of ERRATA E3 (finite at κ = 0). Frames chain by eq (16): Σ0 = I, Σk = T_1 ⋯ T_k.

In "curvature" coordinates the paper frame uses κ = |(κx, κy)|, φ = atan2(κy, κx), and φ = 0 at
κ = 0 (ERRATA E4); it is not differentiable there (ERRATA E17.2).

Tendons (ERRATA C.3, E7, S10): a tendon of segment i runs through holes at radius R_i and angle
β_ij of every disk from the robot's base to the end disk of segment i. Inside a segment k it has
length

* arcs:  ℓ_k − R κ_k ℓ_k cos(φ_k − β)                      (eq 19 generalised)
* disks: n ds cos(δ/2) − 2 n R sin(δ/2) cos(β − φ_k),  ds = ℓ_k/n, δ = κ_k ds   (E7)

(κ_k, φ_k) are the configuration values of segment k as given, in either convention: in the
paper convention this is eq (19) as printed, physical only for m = 1 (ERRATA E17.1).

Jacobians (ERRATA C.1, E9, E12): rows [v; ω], 2m columns.

* ``"spatial"``: (∂T/∂q_j · T⁻¹)∨ in the base frame Σ0,
* ``"body"``:    (T⁻¹ · ∂T/∂q_j)∨ in the moving frame,
* ``"hybrid"``:  [∂p/∂q_j; (∂R/∂q_j Rᵀ)∨], both in base-frame components.

They are computed here from explicit 4 × 4 derivatives of the closed-form segment matrices and
the product rule on the chain (16), not from twist columns and adjoints as the core does.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple, Union

import numpy as np

__all__ = [
    "DEFAULT_TENDON_ANGLES",
    "closed_form_configuration",
    "configuration",
    "disk_frames",
    "forward",
    "frame_at",
    "integrate_backbone",
    "jacobian",
    "se3_exp",
    "segment_transform",
    "tendon_length_jacobian",
    "tendon_lengths",
    "to_curvature",
    "to_kappa_phi",
]

#: The paper's eq (18) placement of three holes (ERRATA C.3): tendon 1 on −y.
DEFAULT_TENDON_ANGLES: Tuple[float, float, float] = (1.5 * math.pi, 5.0 * math.pi / 6.0, math.pi / 6.0)

_CONVENTIONS = ("torsion_free", "paper")
_COORDINATES = ("kappa_phi", "curvature")
_KINDS = ("spatial", "body", "hybrid")
_REFERENCES = ("segment", "base")

ArrayLike = Union[Sequence[float], np.ndarray]

# ---------------------------------------------------------------------------------------------
# Smooth scalar functions (ERRATA E3)
#
# The quotients that cancel near t = 0 are summed from their Taylor series for |t| < _SERIES_BELOW
# and evaluated directly above. The reference uses a wider series range (2.0) than the core, so
# that near the core's own switch-over both agree only if both are right.
# ---------------------------------------------------------------------------------------------
_SERIES_BELOW = 2.0
_SERIES_TERMS = 24  # at |t| = 2 the 24th term is < 1e-40 relative


def _sinc(t: float) -> float:
    """sin(t)/t, 1 at t = 0. sin is accurate to an ulp, so the quotient never cancels."""
    return 1.0 if t == 0.0 else math.sin(t) / t


def _cosc2(t: float) -> float:
    """(1 − cos t)/t² = ½·sinc(t/2)², without cancellation."""
    s = _sinc(0.5 * t)
    return 0.5 * s * s


def _series(t: float, coefficient) -> float:
    """Σ_k coefficient(k)·t^(2k), k = 0 … _SERIES_TERMS − 1."""
    t2 = t * t
    total, power = 0.0, 1.0
    for k in range(_SERIES_TERMS):
        total += coefficient(k) * power
        power *= t2
    return total


def _t_minus_sin_over_t3(t: float) -> float:
    """(t − sin t)/t³ = Σ_k (−1)^k t^(2k)/(2k+3)!  (ERRATA E3)."""
    if abs(t) < _SERIES_BELOW:
        return _series(t, lambda k: (-1.0) ** k / math.factorial(2 * k + 3))
    return (t - math.sin(t)) / t**3


def _dsinc_over_t(t: float) -> float:
    """sinc′(t)/t = (t cos t − sin t)/t³ = Σ_k (−1)^(k+1) (2k+2) t^(2k)/(2k+3)!."""
    if abs(t) < _SERIES_BELOW:
        return _series(t, lambda k: (-1.0) ** (k + 1) * (2 * k + 2) / math.factorial(2 * k + 3))
    return (t * math.cos(t) - math.sin(t)) / t**3


def _dcosc2_over_t(t: float) -> float:
    """cosc2′(t)/t = (t sin t − 2(1 − cos t))/t⁴ = Σ_k (−1)^(k+1) (2k+2) t^(2k)/(2k+4)!."""
    if abs(t) < _SERIES_BELOW:
        return _series(t, lambda k: (-1.0) ** (k + 1) * (2 * k + 2) / math.factorial(2 * k + 4))
    return (t * math.sin(t) - 2.0 * (1.0 - math.cos(t))) / t**4


# ---------------------------------------------------------------------------------------------
# Small Lie-group helpers
# ---------------------------------------------------------------------------------------------
def _hat(w: ArrayLike) -> np.ndarray:
    """so(3) matrix of a 3-vector: hat(w) @ x = w × x."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _vee3(m: np.ndarray) -> np.ndarray:
    """Inverse of _hat for the skew part of a 3 × 3 matrix."""
    return np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]]) * 0.5


def _vee6(x: np.ndarray) -> np.ndarray:
    """Twist coordinates [v; ω] of a 4 × 4 element of se(3)."""
    return np.concatenate([x[:3, 3], _vee3(x[:3, :3])])


def _homogeneous(r: np.ndarray, p: ArrayLike) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = p
    return t


def _inverse(t: np.ndarray) -> np.ndarray:
    r, p = t[:3, :3], t[:3, 3]
    return _homogeneous(r.T, -r.T @ p)


def _rz(phi: float) -> np.ndarray:
    """4 × 4 rotation about z by φ, eq (11)."""
    c, s = math.cos(phi), math.sin(phi)
    return _homogeneous(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.zeros(3))


#: se(3) generator of rotations about z (eq 3), as a 4 × 4 matrix.
_Z_HAT = np.zeros((4, 4))
_Z_HAT[0, 1], _Z_HAT[1, 0] = -1.0, 1.0


def se3_exp(xi: ArrayLike) -> np.ndarray:
    """Matrix exponential of the twist ξ = [v; ω] (ω may have any norm, including 0).

    Closed form (Rodrigues for SO(3), and the left Jacobian V for the translation):
    with θ = |ω| and W = ω̂,

        R = I + sinc(θ)·W + (1 − cos θ)/θ²·W²
        p = (I + (1 − cos θ)/θ²·W + (θ − sin θ)/θ³·W²)·v

    every coefficient evaluated without cancellation (ERRATA E3).
    """
    xi = np.asarray(xi, dtype=np.float64)
    v, w = xi[:3], xi[3:]
    theta = math.sqrt(float(w @ w))
    big_w = _hat(w)
    w2 = big_w @ big_w
    r = np.eye(3) + _sinc(theta) * big_w + _cosc2(theta) * w2
    v_mat = np.eye(3) + _cosc2(theta) * big_w + _t_minus_sin_over_t3(theta) * w2
    return _homogeneous(r, v_mat @ v)


# ---------------------------------------------------------------------------------------------
# Argument handling
# ---------------------------------------------------------------------------------------------
def _choice(name: str, value: str, allowed: Tuple[str, ...]) -> str:
    if value not in allowed:
        raise ValueError(f"{name}: unknown value {value!r}, expected one of {allowed}")
    return value


def _segment_lengths(lengths: ArrayLike) -> np.ndarray:
    ell = np.array(lengths, dtype=np.float64).reshape(-1)
    if ell.size == 0 or not np.all(np.isfinite(ell)) or np.any(ell <= 0.0):
        raise ValueError(f"lengths: expected a non-empty sequence of positive arc lengths (m), got {lengths!r}")
    return ell


def _config(q: ArrayLike, m: int) -> np.ndarray:
    q = np.array(q, dtype=np.float64)
    if q.shape != (2 * m,):
        raise ValueError(f"q: expected shape ({2 * m},), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("q: must be finite")
    return q


def _per_segment(name: str, value, m: int) -> list:
    """A scalar (or None) broadcast to m segments, or a sequence of m values."""
    if value is None or np.isscalar(value):
        return [value] * m
    value = list(value)
    if len(value) != m:
        raise ValueError(f"{name}: expected a scalar or {m} values, got {len(value)}")
    return value


def _angles_per_segment(tendon_angles, m: int) -> list:
    """None → default angles everywhere; one flat sequence → the same for every segment;
    otherwise one sequence of angles per segment."""
    if tendon_angles is None:
        return [np.array(DEFAULT_TENDON_ANGLES)] * m
    items = list(tendon_angles)
    if len(items) > 0 and np.isscalar(items[0]):
        return [np.array(items, dtype=np.float64)] * m
    if len(items) != m:
        raise ValueError(f"tendon_angles: expected one sequence of angles per segment ({m}), got {len(items)}")
    return [np.array(DEFAULT_TENDON_ANGLES) if a is None else np.array(a, dtype=np.float64) for a in items]


def to_curvature(q: ArrayLike) -> np.ndarray:
    """[κ1, φ1, …] → [κ1 cos φ1, κ1 sin φ1, …] (1/m)."""
    q = np.asarray(q, dtype=np.float64)
    out = np.empty_like(q)
    out[..., 0::2] = q[..., 0::2] * np.cos(q[..., 1::2])
    out[..., 1::2] = q[..., 0::2] * np.sin(q[..., 1::2])
    return out


def to_kappa_phi(q: ArrayLike) -> np.ndarray:
    """[κx1, κy1, …] → [κ1, φ1, …] with κ ≥ 0, φ = atan2(κy, κx) ∈ (−π, π], φ = 0 at κ = 0."""
    q = np.asarray(q, dtype=np.float64)
    out = np.empty_like(q)
    out[..., 0::2] = np.hypot(q[..., 0::2], q[..., 1::2])
    out[..., 1::2] = np.arctan2(q[..., 1::2], q[..., 0::2])
    out[..., 1::2] = np.where(out[..., 0::2] > 0.0, out[..., 1::2], 0.0)
    # atan2 gives −π for (negative, −0.0); the documented range is (−π, π]
    out[..., 1::2] = np.where(out[..., 1::2] == -math.pi, math.pi, out[..., 1::2])
    return out


def _kappa_phi_pair(a: float, b: float, coordinates: str) -> Tuple[float, float]:
    """(κ, φ) of one segment; in curvature coordinates κ = |(κx, κy)| and φ = 0 at κ = 0."""
    if coordinates == "kappa_phi":
        return a, b
    kappa = math.hypot(a, b)
    return kappa, (math.atan2(b, a) if kappa > 0.0 else 0.0)


def _curvature_pair(a: float, b: float, coordinates: str) -> Tuple[float, float]:
    """(κx, κy) of one segment."""
    if coordinates == "curvature":
        return a, b
    return a * math.cos(b), a * math.sin(b)


# ---------------------------------------------------------------------------------------------
# Forward kinematics
# ---------------------------------------------------------------------------------------------
def segment_transform(
    length: float,
    a: float,
    b: float,
    convention: str = "torsion_free",
    coordinates: str = "kappa_phi",
) -> np.ndarray:
    """The 4 × 4 transform T_i^{i−1} of one segment of arc length ``length`` (m) with
    configuration (a, b) = (κ, φ) or (κx, κy), from the matrix exponentials of eq (5)."""
    _choice("convention", convention, _CONVENTIONS)
    _choice("coordinates", coordinates, _COORDINATES)
    if convention == "paper":
        kappa, phi = _kappa_phi_pair(a, b, coordinates)
        xi_rot = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # eq (1)
        xi_inp = np.array([0.0, 0.0, 1.0, 0.0, kappa, 0.0])  # eq (2)
        return se3_exp(xi_rot * phi) @ se3_exp(xi_inp * length)  # eq (5)
    kx, ky = _curvature_pair(a, b, coordinates)
    # torsion-free: one twist, the curvature axis u = (−κy, κx, 0) ⟂ to the bending plane (D1)
    return se3_exp(length * np.array([0.0, 0.0, 1.0, -ky, kx, 0.0]))


def forward(
    lengths: ArrayLike,
    q: ArrayLike,
    convention: str = "torsion_free",
    coordinates: str = "kappa_phi",
) -> np.ndarray:
    """Frames Σ0 … Σm of the chain (eq 16), shape (m+1, 4, 4); Σ0 is the identity.

    ``lengths``: the m segment arc lengths ℓ_i (m). ``q``: (2m,) configuration, [κ_i, φ_i]
    (1/m, rad) or [κx_i, κy_i] (1/m). Translations are in metres.
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    _choice("convention", convention, _CONVENTIONS)
    _choice("coordinates", coordinates, _COORDINATES)
    frames = np.empty((m + 1, 4, 4))
    frames[0] = np.eye(4)
    for i in range(m):
        frames[i + 1] = frames[i] @ segment_transform(ell[i], q[2 * i], q[2 * i + 1], convention, coordinates)
    return frames


def _locate(ell: np.ndarray, s: float) -> Tuple[int, float]:
    """Segment index and arc length inside it for an arc length s from the base."""
    total = float(np.sum(ell))
    if not (np.isfinite(s) and 0.0 <= s <= total * (1.0 + 1e-15)):
        raise ValueError(f"s: arc length must be in [0, {total}] m, got {s}")
    starts = np.concatenate([[0.0], np.cumsum(ell)])
    for i in range(ell.size):
        if s <= starts[i + 1]:
            return i, min(max(s - starts[i], 0.0), ell[i])
    return ell.size - 1, float(ell[-1])


def frame_at(
    lengths: ArrayLike,
    q: ArrayLike,
    s: float,
    convention: str = "torsion_free",
    coordinates: str = "kappa_phi",
) -> np.ndarray:
    """The 4 × 4 frame at arc length ``s`` (m) from the base: the frames of the segments before
    it, then the segment containing s cut at the local arc length (same κ, φ)."""
    ell = _segment_lengths(lengths)
    q = _config(q, ell.size)
    if s == 0.0:
        return np.eye(4)
    seg, sigma = _locate(ell, s)
    t = forward(ell, q, convention, coordinates)[seg]
    return t @ segment_transform(sigma, q[2 * seg], q[2 * seg + 1], convention, coordinates)


# ---------------------------------------------------------------------------------------------
# Closed-form segment matrices and their explicit derivatives (for the Jacobians)
# ---------------------------------------------------------------------------------------------
def _planar_arc(length: float, kappa: float) -> Tuple[np.ndarray, np.ndarray]:
    """E(κ) = exp(ξ̂_inp ℓ) (eq 7, 13, 15) and dE/dκ, both 4 × 4, bending in the x–z plane.

    R = Ry(t), p = ℓ·[(1 − cos t)/t, 0, sinc t]; dR/dκ = ℓ·Ry′(t),
    dp/dκ = ℓ²·[g′(t), 0, sinc′(t)] with g(t) = (1 − cos t)/t = sin²(t/2)/(t/2), in the robust
    forms g′(t) = ½ sinc(t/2)(2 cos(t/2) − sinc(t/2)) and sinc′(t) = t·(sinc′(t)/t).
    """
    t = kappa * length
    c, s = math.cos(t), math.sin(t)
    half = _sinc(0.5 * t)
    e = _homogeneous(
        np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]),
        [length * t * _cosc2(t), 0.0, length * _sinc(t)],
    )
    de = np.zeros((4, 4))
    de[:3, :3] = length * np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])
    dg = 0.5 * half * (2.0 * math.cos(0.5 * t) - half)
    de[:3, 3] = length**2 * np.array([dg, 0.0, t * _dsinc_over_t(t)])
    return e, de


def _torsion_free_curvature(length: float, kx: float, ky: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T_tf(κx, κy) and its derivatives ∂T/∂κx, ∂T/∂κy (4 × 4 each), analytic at κ = 0.

    With A = ℓ·û, u = (−κy, κx, 0), t = ℓ|κ|:
        R = I + sinc(t) A + cosc2(t) A²,   p = ℓ²·cosc2(t)·(κx, κy, 0) + ℓ·sinc(t)·e3.
    Since ∂t/∂κx = ℓ²κx/t, every derivative of a function of t carries f(t)/t, which is smooth.
    """
    l2 = length * length
    t = length * math.hypot(kx, ky)
    sn, cc = _sinc(t), _cosc2(t)
    f1, f2 = _dsinc_over_t(t), _dcosc2_over_t(t)
    a = length * _hat([-ky, kx, 0.0])
    a2 = a @ a
    r = np.eye(3) + sn * a + cc * a2
    p = l2 * cc * np.array([kx, ky, 0.0]) + length * sn * np.array([0.0, 0.0, 1.0])
    t_mat = _homogeneous(r, p)
    derivs = []
    # (∂A/∂κx, κx, e1) and (∂A/∂κy, κy, e2)
    for da, k, e in (
        (length * _hat([0.0, 1.0, 0.0]), kx, np.array([1.0, 0.0, 0.0])),
        (length * _hat([-1.0, 0.0, 0.0]), ky, np.array([0.0, 1.0, 0.0])),
    ):
        dt_factor = l2 * k  # (∂t/∂κ_·)·t
        dr = dt_factor * f1 * a + sn * da + dt_factor * f2 * a2 + cc * (da @ a + a @ da)
        dp = l2 * (dt_factor * f2 * np.array([kx, ky, 0.0]) + cc * e) + length * dt_factor * f1 * np.array(
            [0.0, 0.0, 1.0]
        )
        d = np.zeros((4, 4))
        d[:3, :3] = dr
        d[:3, 3] = dp
        derivs.append(d)
    return t_mat, derivs[0], derivs[1]


def _segment_and_derivatives(
    length: float, a: float, b: float, convention: str, coordinates: str
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T of one segment and ∂T/∂a, ∂T/∂b (4 × 4), (a, b) the segment's two coordinates."""
    if coordinates == "kappa_phi":
        kappa, phi = a, b
        e, de = _planar_arc(length, kappa)
        rz, rz_inv = _rz(phi), _rz(-phi)
        if convention == "torsion_free":
            t = rz @ e @ rz_inv  # Rz(φ)·E(κ)·Rz(−φ)
            return t, rz @ de @ rz_inv, _Z_HAT @ t - t @ _Z_HAT
        t = rz @ e  # eq (5): Rz(φ)·E(κ)
        return t, rz @ de, _Z_HAT @ t
    kx, ky = a, b
    t_tf, d_x, d_y = _torsion_free_curvature(length, kx, ky)
    if convention == "torsion_free":
        return t_tf, d_x, d_y
    # paper frame in curvature coordinates: T_tf(κx, κy)·Rz(φ), φ = atan2(κy, κx)
    k2 = kx * kx + ky * ky
    if k2 == 0.0:
        raise ValueError(
            "q: the paper-convention frame is not differentiable in curvature coordinates at κ = 0 (ERRATA E17.2)"
        )
    phi = math.atan2(ky, kx)
    rz = _rz(phi)
    t = t_tf @ rz
    return t, d_x @ rz + t @ _Z_HAT * (-ky / k2), d_y @ rz + t @ _Z_HAT * (kx / k2)


def jacobian(
    lengths: ArrayLike,
    q: ArrayLike,
    point: Optional[int] = None,
    kind: str = "hybrid",
    convention: str = "torsion_free",
    coordinates: str = "kappa_phi",
    *,
    s: Optional[float] = None,
) -> np.ndarray:
    """The 6 × 2m Jacobian of frame Σ_point (default the tip, point = m) or of the frame at arc
    length ``s`` (m), rows [v; ω].

    Method: product rule on the chain, ∂T/∂q_j = T_0^{i−1}·∂T_i/∂q_j·T_i^{k}, with the explicit
    4 × 4 segment derivatives; then (∂T·T⁻¹)∨ (spatial), (T⁻¹·∂T)∨ (body) or
    [∂p; (∂R·Rᵀ)∨] (hybrid). Columns of segments beyond the point are zero.
    Units: linear rows in m per unit of q_j, angular rows in rad per unit of q_j.
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    _choice("kind", kind, _KINDS)
    _choice("convention", convention, _CONVENTIONS)
    _choice("coordinates", coordinates, _COORDINATES)
    if s is not None and point is not None:
        raise ValueError("point, s: give at most one")
    if s is not None:
        s = float(s)
        if s == 0.0:
            return np.zeros((6, 2 * m))
        last, sigma = _locate(ell, s)
    else:
        k = m if point is None else int(point)
        if not 0 <= k <= m:
            raise ValueError(f"point: frame index must be in 0..{m}, got {point}")
        if k == 0:
            return np.zeros((6, 2 * m))
        last, sigma = k - 1, float(ell[k - 1])
    # segment matrices and derivatives up to the point (the last one cut at sigma)
    mats, ders = [], []
    for i in range(last + 1):
        li = sigma if i == last else float(ell[i])
        t, da, db = _segment_and_derivatives(li, q[2 * i], q[2 * i + 1], convention, coordinates)
        mats.append(t)
        ders.append((da, db))
    # prefix[i] = T_0^{i}, suffix[i] = T_{i}^{last+1} (product of mats[i:])
    prefix = [np.eye(4)]
    for t in mats:
        prefix.append(prefix[-1] @ t)
    suffix = [np.eye(4)] * (last + 2)
    for i in range(last, -1, -1):
        suffix[i] = mats[i] @ suffix[i + 1]
    total = prefix[-1]
    total_inv = _inverse(total)
    out = np.zeros((6, 2 * m))
    for i in range(last + 1):
        for c, d in enumerate(ders[i]):
            dt = prefix[i] @ d @ suffix[i + 1]
            if kind == "spatial":
                col = _vee6(dt @ total_inv)
            elif kind == "body":
                col = _vee6(total_inv @ dt)
            else:
                col = np.concatenate([dt[:3, 3], _vee3(dt[:3, :3] @ total[:3, :3].T)])
            out[:, 2 * i + c] = col
    return out


# ---------------------------------------------------------------------------------------------
# Backbone ODE (independent check of forward)
# ---------------------------------------------------------------------------------------------
def integrate_backbone(
    lengths: ArrayLike,
    q: ArrayLike,
    convention: str = "torsion_free",
    coordinates: str = "kappa_phi",
    steps_per_segment: int = 400,
) -> Tuple[np.ndarray, np.ndarray]:
    """Integrates the Cosserat-rod kinematics ṗ = R·e3, Ṙ = R·û with RK4.

    The body curvature u is constant within a segment:

    * torsion-free: u = (−κ sin φ, κ cos φ, 0) in the disk frame;
    * paper: the frame is rolled by Rz(φ_i) at the start of segment i (eq 5), after which
      u = (0, κ, 0).

    Returns ``(frames, points)``: the frames at the segment ends, shape (m+1, 4, 4), and the
    backbone points at every step, shape (m·steps_per_segment + 1, 3), in metres.
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    _choice("convention", convention, _CONVENTIONS)
    _choice("coordinates", coordinates, _COORDINATES)
    n = int(steps_per_segment)
    if n < 1:
        raise ValueError(f"steps_per_segment: must be at least 1, got {steps_per_segment}")

    def rhs(r: np.ndarray, u_hat: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        return r[:, 2].copy(), r @ u_hat

    p, r = np.zeros(3), np.eye(3)
    frames = [np.eye(4)]
    points = [p.copy()]
    for i in range(m):
        a, b = q[2 * i], q[2 * i + 1]
        if convention == "torsion_free":
            kx, ky = _curvature_pair(a, b, coordinates)
            u = np.array([-ky, kx, 0.0])
        else:
            kappa, phi = _kappa_phi_pair(a, b, coordinates)
            r = r @ _rz(phi)[:3, :3]
            u = np.array([0.0, kappa, 0.0])
        u_hat = _hat(u)
        h = ell[i] / n
        for _ in range(n):
            k1p, k1r = rhs(r, u_hat)
            k2p, k2r = rhs(r + 0.5 * h * k1r, u_hat)
            k3p, k3r = rhs(r + 0.5 * h * k2r, u_hat)
            k4p, k4r = rhs(r + h * k3r, u_hat)
            p = p + h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
            r = r + h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r)
            points.append(p.copy())
        frames.append(_homogeneous(r, p))
    return np.array(frames), np.array(points)


# ---------------------------------------------------------------------------------------------
# Discrete disk chain (torsion-free)
# ---------------------------------------------------------------------------------------------
def disk_frames(
    lengths: ArrayLike,
    q: ArrayLike,
    disks: Union[int, Sequence[int]],
    coordinates: str = "kappa_phi",
) -> np.ndarray:
    """Frames of the base disk and of every disk of the chain, shape (1 + Σn_i, 4, 4).

    Between consecutive disks of segment i (n_i disks, gap ds = ℓ_i/n_i): a straight half-link
    ds/2 along z, a bend δ = κ·ds about the axis (−sin φ, cos φ, 0), and another half-link.
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    counts = [int(n) for n in _per_segment("disks", disks, m)]
    if any(n < 1 for n in counts):
        raise ValueError(f"disks: each must be a positive integer, got {counts}")
    frames = [np.eye(4)]
    for i in range(m):
        kappa, phi = _kappa_phi_pair(q[2 * i], q[2 * i + 1], coordinates)
        ds = ell[i] / counts[i]
        half = _homogeneous(np.eye(3), [0.0, 0.0, 0.5 * ds])
        axis = np.array([-math.sin(phi), math.cos(phi), 0.0])
        bend = se3_exp(np.concatenate([np.zeros(3), axis * kappa * ds]))
        step = half @ bend @ half
        for _ in range(counts[i]):
            frames.append(frames[-1] @ step)
    return np.array(frames)


# ---------------------------------------------------------------------------------------------
# Tendons
# ---------------------------------------------------------------------------------------------
def _passage(length: float, kappa: float, phi: float, radius: float, beta: float, disks: Optional[int]) -> float:
    """Length (m) of a tendon at hole (radius, beta) inside one segment with configuration
    (κ, φ): the arc law of eq (19)/C.3 or the disk-chord law of ERRATA E7."""
    if disks is None:
        return length - radius * kappa * length * math.cos(phi - beta)
    n = int(disks)
    ds = length / n
    delta = kappa * ds
    return n * ds * math.cos(0.5 * delta) - 2.0 * n * radius * math.sin(0.5 * delta) * math.cos(beta - phi)


def _passage_gradient(length: float, kx: float, ky: float, radius: float, beta: float, disks: Optional[int]):
    """∂(passage)/∂(κx, κy), smooth at κ = 0 (used for the tendon-length Jacobian)."""
    cb, sb = math.cos(beta), math.sin(beta)
    if disks is None:
        return np.array([-radius * length * cb, -radius * length * sb])
    # L = ℓ cos(δ/2) − R ℓ sinc(δ/2) (κx cos β + κy sin β), δ/2 = κ ds/2
    n = int(disks)
    ds = length / n
    h = 0.5 * ds
    x = h * math.hypot(kx, ky)
    u = kx * cb + ky * sb
    # d cos(x)/dκx = −sin(x)·h·κx·h/x = −h²·κx·sinc(x);  d sinc(x)/dκx = h²·κx·sinc′(x)/x
    dcos = -h * h * _sinc(x) * np.array([kx, ky])
    dsinc = h * h * _dsinc_over_t(x) * np.array([kx, ky])
    return length * (dcos - radius * (dsinc * u + _sinc(x) * np.array([cb, sb])))


def tendon_lengths(
    lengths: ArrayLike,
    tendon_radius: Union[float, Sequence[float]],
    tendon_angles,
    q: ArrayLike,
    reference: str = "segment",
    coordinates: str = "kappa_phi",
    disks: Union[int, Sequence[Optional[int]], None] = None,
) -> np.ndarray:
    """Tendon lengths (m), segment 1's tendons first, each segment's in ``tendon_angles`` order.

    ``tendon_radius``: R_i (m), a scalar or one per segment. ``tendon_angles``: hole angles β_ij
    (rad): None (the default 3π/2, 5π/6, π/6), one sequence for all segments, or one sequence
    per segment. ``disks``: None (arcs) or the number of disks n_i per segment (E7 chords).
    ``reference="segment"``: the length inside the tendon's own segment (eq 19);
    ``"base"``: summed over every segment from the base to the tendon's own (S10).
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    _choice("reference", reference, _REFERENCES)
    _choice("coordinates", coordinates, _COORDINATES)
    radii = [float(r) for r in _per_segment("tendon_radius", tendon_radius, m)]
    angles = _angles_per_segment(tendon_angles, m)
    counts = _per_segment("disks", disks, m)
    out = []
    for i in range(m):
        first = 0 if reference == "base" else i
        for beta in angles[i]:
            total = 0.0
            for k in range(first, i + 1):
                kappa, phi = _kappa_phi_pair(q[2 * k], q[2 * k + 1], coordinates)
                total += _passage(ell[k], kappa, phi, radii[i], float(beta), counts[k])
            out.append(total)
    return np.array(out)


def tendon_length_jacobian(
    lengths: ArrayLike,
    tendon_radius: Union[float, Sequence[float]],
    tendon_angles,
    q: ArrayLike,
    reference: str = "segment",
    coordinates: str = "kappa_phi",
    disks: Union[int, Sequence[Optional[int]], None] = None,
) -> np.ndarray:
    """∂(tendon lengths)/∂q, shape (n_tendons, 2m) (ERRATA E19). Arguments as in
    :func:`tendon_lengths`. Computed from the gradient in (κx, κy) and the chain rule
    ∂/∂κ = cos φ ∂/∂κx + sin φ ∂/∂κy, ∂/∂φ = −κy ∂/∂κx + κx ∂/∂κy."""
    ell = _segment_lengths(lengths)
    m = ell.size
    q = _config(q, m)
    _choice("reference", reference, _REFERENCES)
    _choice("coordinates", coordinates, _COORDINATES)
    radii = [float(r) for r in _per_segment("tendon_radius", tendon_radius, m)]
    angles = _angles_per_segment(tendon_angles, m)
    counts = _per_segment("disks", disks, m)
    rows = []
    for i in range(m):
        first = 0 if reference == "base" else i
        for beta in angles[i]:
            row = np.zeros(2 * m)
            for k in range(first, i + 1):
                kx, ky = _curvature_pair(q[2 * k], q[2 * k + 1], coordinates)
                g = _passage_gradient(ell[k], kx, ky, radii[i], float(beta), counts[k])
                if coordinates == "kappa_phi":
                    c, s = math.cos(q[2 * k + 1]), math.sin(q[2 * k + 1])
                    g = np.array([c * g[0] + s * g[1], -ky * g[0] + kx * g[1]])
                row[2 * k : 2 * k + 2] = g
            rows.append(row)
    return np.array(rows)


def closed_form_configuration(l1: float, l2: float, l3: float, tendon_radius: float) -> Tuple[float, float]:
    """(κ', φ) from three tendon lengths at the default holes: eq (26) with atan2 (ERRATA E4) and
    eq (31) with Q in its non-cancelling form (ERRATA notation):

        φ = atan2(2l1 − l2 − l3, √3(l2 − l3)),   κ' = 2√Q/(R·(l1 + l2 + l3)),
        Q = ((l1 − l2)² + (l2 − l3)² + (l3 − l1)²)/2.

    For arcs κ' = κ; for disk chords κ' = 2 tan(δ/2)/ds (E7). φ = 0 when κ' = 0.
    """
    q_sum = 0.5 * ((l1 - l2) ** 2 + (l2 - l3) ** 2 + (l3 - l1) ** 2)
    kappa = 2.0 * math.sqrt(q_sum) / (tendon_radius * (l1 + l2 + l3))
    phi = math.atan2(2.0 * l1 - l2 - l3, math.sqrt(3.0) * (l2 - l3)) if kappa > 0.0 else 0.0
    return kappa, phi


def _is_default_triple(beta: np.ndarray) -> bool:
    return beta.shape == (3,) and np.allclose(beta, DEFAULT_TENDON_ANGLES, rtol=0.0, atol=1e-15)


def configuration(
    lengths: ArrayLike,
    tendon_radius: Union[float, Sequence[float]],
    tendon_lengths: ArrayLike,
    reference: str = "segment",
    coordinates: str = "kappa_phi",
    tendon_angles=None,
    disks: Union[int, Sequence[Optional[int]], None] = None,
    tolerance: float = 1e-6,
) -> np.ndarray:
    """Configuration (2m,) from tendon lengths (m), the inverse of :func:`tendon_lengths`.

    For a segment with the three default holes it uses the closed forms (26) with atan2 and (31)
    (:func:`closed_form_configuration`); otherwise a least-squares fit of
    L_j = a − b cos β_j − c sin β_j. For disks it inverts κ' = 2 tan(δ/2)/ds by
    δ = 2 atan(κ' ds/2) (E7). With ``reference="base"`` the passages through the proximal
    segments are subtracted first, segment by segment (S10).

    Returns κ ≥ 0, φ ∈ (−π, π] (φ = 0 at κ = 0), or (κx, κy).
    Raises ValueError if a length is ≤ 0, the implied backbone length differs from ℓ by more
    than ``tolerance``·ℓ, the lengths do not fit the constant-curvature law within the same
    tolerance, or κR ≥ 1.
    """
    ell = _segment_lengths(lengths)
    m = ell.size
    _choice("reference", reference, _REFERENCES)
    _choice("coordinates", coordinates, _COORDINATES)
    radii = [float(r) for r in _per_segment("tendon_radius", tendon_radius, m)]
    angles = _angles_per_segment(tendon_angles, m)
    counts = _per_segment("disks", disks, m)
    measured = np.array(tendon_lengths, dtype=np.float64).reshape(-1)
    n_total = sum(a.size for a in angles)
    if measured.shape != (n_total,):
        raise ValueError(f"tendon_lengths: expected shape ({n_total},), got {measured.shape}")
    if not np.all(np.isfinite(measured)) or np.any(measured <= 0.0):
        raise ValueError("tendon_lengths: must be finite and > 0 m")
    q = np.zeros(2 * m)  # kappa_phi, filled segment by segment
    start = 0
    for i in range(m):
        beta = angles[i]
        own = measured[start : start + beta.size].copy()
        start += beta.size
        if reference == "base":
            for k in range(i):
                for j in range(beta.size):
                    own[j] -= _passage(ell[k], q[2 * k], q[2 * k + 1], radii[i], float(beta[j]), counts[k])
        if np.any(own <= 0.0):
            raise ValueError(f"tendon_lengths: segment {i + 1}: non-positive length inside the segment")
        r = radii[i]
        # a: the offset (the chord or arc length of the backbone), (b, c) ∝ (κx, κy)
        if _is_default_triple(beta):
            kappa_prime, phi = closed_form_configuration(own[0], own[1], own[2], r)
            a = float(np.mean(own))
        else:
            design = np.column_stack([np.ones(beta.size), -np.cos(beta), -np.sin(beta)])
            (a, b, c), *_ = np.linalg.lstsq(design, own, rcond=None)
            kappa_prime = math.hypot(b, c) / (r * a)
            phi = math.atan2(c, b) if kappa_prime > 0.0 else 0.0
            residual = own - design @ np.array([a, b, c])
            if np.max(np.abs(residual)) > tolerance * ell[i]:
                raise ValueError(
                    f"tendon_lengths: segment {i + 1}: lengths off the constant-curvature law by "
                    f"{np.max(np.abs(residual)):.3e} m"
                )
        if counts[i] is None:
            kappa, expected = kappa_prime, ell[i]
        else:
            ds = ell[i] / int(counts[i])
            delta = 2.0 * math.atan(0.5 * kappa_prime * ds)
            kappa, expected = delta / ds, ell[i] * math.cos(0.5 * delta)
        if abs(a - expected) > tolerance * ell[i]:
            raise ValueError(
                f"tendon_lengths: segment {i + 1}: implied backbone {a:.9g} m, expected {expected:.9g} m "
                f"(inextensibility violated beyond tolerance {tolerance}·ℓ)"
            )
        if kappa * r >= 1.0:
            raise ValueError(f"tendon_lengths: segment {i + 1}: κ·R = {kappa * r:.4f} ≥ 1 (ERRATA S4)")
        q[2 * i], q[2 * i + 1] = kappa, phi
    return to_curvature(q) if coordinates == "curvature" else q
