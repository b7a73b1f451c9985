"""A straightforward, fast numpy implementation of the PCC model: the numpy peer of the benchmarks.

Same model as :mod:`tdcr` (piecewise constant curvature, SI units, q = [κ1, φ1, κ2, φ2, …],
twists [v; ω]), written independently of the Rust core and of ``tests/oracles/reference.py``. Where the
reference is written for clarity (explicit 4 × 4 derivatives, Python loops), this one is written
the way a numpy user would write it for speed:

* every per-segment quantity is computed for all segments at once (arrays of shape (…, m));
* the only Python loop is the chain product Σk = Σk−1·T_k (m small matmuls);
* the Jacobian is assembled from closed-form local twists and one adjoint per segment;
* any leading axes of q are a batch: the same code is the per-call and the vectorised batch
  implementation (q of shape (2m,) or (N, 2m)).

The functions take the array module ``xp`` as a parameter (numpy by default), and use only
functional operations (no in-place writes), so the *same* code runs under ``jax.numpy`` and can
be ``jax.jit``-ed and ``jax.vmap``-ed (see ``benchmarks/peers.py``). Only the torsion-free and
paper conventions in "kappa_phi" coordinates, tip Jacobians, and arc tendons (no disks) are
implemented: what the benchmarks measure.

Formulas (t = κℓ, c = cos t, s = sin t, all quotients in non-cancelling forms):

* segment: R_tf = Rz(φ)Ry(t)Rz(−φ) = I + s·[u]× + (1 − c)[u]×², u = (−sin φ, cos φ, 0);
  p = (cos φ·ℓ(1 − c)/t, sin φ·ℓ(1 − c)/t, ℓ·sin(t)/t); paper frame R_tf·Rz(φ), same p.
* local twists (∂T/∂q_j·T⁻¹)∨ in the segment's base frame:
  κ: v = (−ℓ² cosc2(t)·cos φ, −ℓ² cosc2(t)·sin φ, ℓ²·t·(t − s)/t³), ω = ℓ·(−sin φ, cos φ, 0);
  φ (torsion-free): v = (ℓ(1 − c)/t·c − ℓ sinc(t)·s)·(−sin φ, cos φ, 0), ω = e3 − R e3;
  φ (paper): v = 0, ω = e3.
* spatial column: Ad_{Σ_{i−1}} of the local twist; hybrid: v + ω × p_tip moved to the tip point.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

__all__ = ["NumpyPCC", "dcm_position", "forward", "jacobian", "segment_transforms", "tendon_lengths"]

_DEFAULT_ANGLES = (1.5 * math.pi, 5.0 * math.pi / 6.0, math.pi / 6.0)


# ----------------------------------------------------------------------------------------------
# Smooth scalar functions, elementwise
# ----------------------------------------------------------------------------------------------
def _sinc(xp, t):
    """sin(t)/t, 1 at t = 0 (the quotient never cancels: sin is accurate to an ulp)."""
    zero = t == 0.0
    safe = xp.where(zero, 1.0, t)
    return xp.where(zero, 1.0, xp.sin(safe) / safe)


def _cosc2(xp, t):
    """(1 − cos t)/t² = ½ sinc(t/2)²."""
    h = _sinc(xp, 0.5 * t)
    return 0.5 * h * h


def _tms3(xp, t):
    """(t − sin t)/t³: Taylor series below |t| = 0.25 (error < 1e-19), direct above (< 2e-14)."""
    t2 = t * t
    series = 1.0 / 6.0 - t2 * (
        1.0 / 120.0 - t2 * (1.0 / 5040.0 - t2 * (1.0 / 362880.0 - t2 * (1.0 / 39916800.0 - t2 / 6227020800.0)))
    )
    small = xp.abs(t) < 0.25
    safe = xp.where(small, 1.0, t)
    direct = (safe - xp.sin(safe)) / (safe * safe * safe)
    return xp.where(small, series, direct)


def _pack(xp, items, axis=-1):
    """``xp.stack(items, axis)`` for arrays of one shape. numpy: ``np.array`` (one C call) and a
    transposed view, several times faster than ``np.stack`` for small arrays; jax: ``jnp.stack``."""
    if xp is not np or np.size(items[0]) > 64:  # large (batches): a contiguous result
        return xp.stack(items, axis=axis)
    out = np.array(items)
    nd = out.ndim
    axis = axis % nd
    if axis == 0:
        return out
    perm = tuple(range(1, axis + 1)) + (0,) + tuple(range(axis + 1, nd))
    return out.transpose(perm)


def _cross(xp, a, b):
    return _pack(
        xp,
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
    )


# ----------------------------------------------------------------------------------------------
# Model
# ----------------------------------------------------------------------------------------------
def _segment_terms(xp, ell, q):
    """Per-segment trig terms, each of shape (…, m)."""
    kappa, phi = q[..., 0::2], q[..., 1::2]
    t = kappa * ell
    c, s = xp.cos(t), xp.sin(t)
    h = xp.sin(0.5 * t)
    omc = 2.0 * h * h  # 1 − cos t without cancellation
    cp, sp = xp.cos(phi), xp.sin(phi)
    cc = _cosc2(xp, t)
    px = ell * t * cc  # ℓ(1 − c)/t
    pz = ell * _sinc(xp, t)  # ℓ sin(t)/t
    return t, c, s, omc, cp, sp, cc, px, pz


def _local(xp, ell, q, convention):
    """(terms, local transforms (…, m, 4, 4))."""
    terms = _segment_terms(xp, ell, q)
    t, c, s, omc, cp, sp, _cc, px, pz = terms
    zero, one = xp.zeros_like(t), xp.ones_like(t)
    # torsion-free rotation, columns r0 r1 r2
    r00, r01, r02 = 1.0 - omc * cp * cp, -omc * sp * cp, s * cp
    r10, r11, r12 = -omc * sp * cp, 1.0 - omc * sp * sp, s * sp
    r20, r21, r22 = -s * cp, -s * sp, c
    if convention == "paper":  # R_tf·Rz(φ): columns (r0 cφ + r1 sφ, −r0 sφ + r1 cφ, r2)
        r00, r01 = r00 * cp + r01 * sp, -r00 * sp + r01 * cp
        r10, r11 = r10 * cp + r11 * sp, -r10 * sp + r11 * cp
        r20, r21 = r20 * cp + r21 * sp, -r20 * sp + r21 * cp
    elif convention != "torsion_free":
        raise ValueError(f"convention: unknown value {convention!r}")
    entries = [
        r00,
        r01,
        r02,
        px * cp,
        r10,
        r11,
        r12,
        px * sp,
        r20,
        r21,
        r22,
        pz,
        zero,
        zero,
        zero,
        one,
    ]
    out = _pack(xp, entries)
    return terms, out.reshape(out.shape[:-1] + (4, 4))


def _chain(xp, local):
    frame = xp.broadcast_to(xp.eye(4), local.shape[:-3] + (4, 4))
    frames = [frame]
    for i in range(local.shape[-3]):
        frame = frame @ local[..., i, :, :]
        frames.append(frame)
    return _pack(xp, frames, axis=-3)


def segment_transforms(ell, q, convention: str = "torsion_free", xp=np):
    """The m local transforms T_i^{i−1}, shape (…, m, 4, 4)."""
    ell = xp.asarray(ell, dtype=xp.float64)
    q = xp.asarray(q, dtype=xp.float64)
    return _local(xp, ell, q, convention)[1]


def forward(ell, q, convention: str = "torsion_free", xp=np):
    """Frames Σ0 … Σm, shape (…, m+1, 4, 4) (eq 16)."""
    ell = xp.asarray(ell, dtype=xp.float64)
    q = xp.asarray(q, dtype=xp.float64)
    return _chain(xp, _local(xp, ell, q, convention)[1])


def jacobian(ell, q, kind: str = "hybrid", convention: str = "torsion_free", xp=np):
    """Tip Jacobian (…, 6, 2m), rows [v; ω], columns [κ1, φ1, κ2, φ2, …].

    ``kind``: "hybrid" ([ṗ; ω] in base components), "spatial" ((Ṫ T⁻¹)∨) or "body" ((T⁻¹ Ṫ)∨).
    """
    ell = xp.asarray(ell, dtype=xp.float64)
    q = xp.asarray(q, dtype=xp.float64)
    terms, local = _local(xp, ell, q, convention)
    frames = _chain(xp, local)
    t, c, s, omc, cp, sp, cc, px, pz = terms
    zero, one = xp.zeros_like(t), xp.ones_like(t)
    l2 = ell * ell
    a = -l2 * cc
    b = l2 * t * _tms3(xp, t)
    if convention == "paper":
        v_p = (zero, zero, zero)
        w_p = (zero, zero, one)
    elif convention == "torsion_free":
        g = px * c - pz * s
        v_p = (-sp * g, cp * g, zero)
        w_p = (-s * cp, -s * sp, omc)
    else:
        raise ValueError(f"convention: unknown value {convention!r}")
    # local twists, (…, m, 2, 3): row 0 the κ column, row 1 the φ column
    v_loc = _pack(xp, [_pack(xp, [a * cp, a * sp, b]), _pack(xp, list(v_p))], axis=-2)
    w_loc = _pack(xp, [_pack(xp, [-sp * ell, cp * ell, zero]), _pack(xp, list(w_p))], axis=-2)
    # Σ_{i−1}ᵀ, (…, m, 3, 3); contiguous: numpy's matmul of stacked small matrices is ~2× faster
    rot_t = xp.swapaxes(frames[..., :-1, :3, :3], -1, -2)
    if xp is np:
        rot_t = np.ascontiguousarray(rot_t)
    pos = frames[..., :-1, None, :3, 3]  # (…, m, 1, 3)
    w_s = w_loc @ rot_t  # rows: R ω
    v_r = v_loc @ rot_t
    if kind == "spatial":
        v = v_r + _cross(xp, pos, w_s)
    elif kind in ("hybrid", "body"):
        v = v_r + _cross(xp, pos - frames[..., -1, None, None, :3, 3], w_s)
    else:
        raise ValueError(f"kind: unknown value {kind!r}")
    cols = xp.concatenate([v, w_s], axis=-1)  # (…, m, 2, 6)
    cols = cols.reshape(cols.shape[:-3] + (-1, 6))  # (…, 2m, 6)
    jac = xp.swapaxes(cols, -1, -2)
    if kind == "body":
        r_tip_t = xp.swapaxes(frames[..., -1, :3, :3], -1, -2)
        jac = xp.concatenate([r_tip_t @ jac[..., :3, :], r_tip_t @ jac[..., 3:, :]], axis=-2)
    return jac


def tendon_lengths(ell, q, segment_of, radius, beta, reference: str = "segment", xp=np):
    """Arc tendon lengths (…, n_tendons).

    ``segment_of[a]``: the segment (0-based) where tendon a ends; ``radius[a]``, ``beta[a]``: its
    hole radius (m) and angle (rad). Inside segment k a tendon has length
    ℓ_k − R κ_k ℓ_k cos(φ_k − β) = ℓ_k − R (cos β·κ_k ℓ_k cos φ_k + sin β·κ_k ℓ_k sin φ_k).
    """
    ell = xp.asarray(ell, dtype=xp.float64)
    q = xp.asarray(q, dtype=xp.float64)
    seg = np.asarray(segment_of)
    k = np.arange(ell.shape[0])
    if reference == "base":
        mask = (k[None, :] <= seg[:, None]).astype(np.float64)
    elif reference == "segment":
        mask = (k[None, :] == seg[:, None]).astype(np.float64)
    else:
        raise ValueError(f"reference: unknown value {reference!r}")
    mask_t = xp.asarray(mask.T)
    kl = q[..., 0::2] * ell
    x = (kl * xp.cos(q[..., 1::2])) @ mask_t
    y = (kl * xp.sin(q[..., 1::2])) @ mask_t
    base = xp.asarray(mask @ np.asarray(ell))
    radius = xp.asarray(radius, dtype=xp.float64)
    beta = xp.asarray(beta, dtype=xp.float64)
    return base - radius * (xp.cos(beta) * x + xp.sin(beta) * y)


def dcm_position(ell, q, tip_velocity, xp=np):
    """q̇ = J_p⁺ ṗ with the hybrid tip-position Jacobian J_p (3 × 2m) and numpy's pinv."""
    jp = jacobian(ell, q, "hybrid", "torsion_free", xp)[..., :3, :]
    return xp.linalg.pinv(jp) @ xp.asarray(tip_velocity)


# ----------------------------------------------------------------------------------------------
# A robot object, like tdcr.Robot (holds the constant model data)
# ----------------------------------------------------------------------------------------------
class NumpyPCC:
    """An m-segment robot: ``lengths`` (m), one ``tendon_radius`` (m) per segment or a scalar,
    ``tendon_angles``: one sequence of hole angles for all segments (default 3π/2, 5π/6, π/6)."""

    def __init__(
        self,
        lengths: Sequence[float],
        tendon_radius=0.015,
        tendon_angles: Optional[Sequence[float]] = None,
        convention: str = "torsion_free",
    ) -> None:
        self.ell = np.asarray(lengths, dtype=np.float64).reshape(-1)
        m = self.ell.size
        radii = np.broadcast_to(np.asarray(tendon_radius, dtype=np.float64), (m,))
        angles = np.asarray(_DEFAULT_ANGLES if tendon_angles is None else tendon_angles, dtype=np.float64)
        self.segment_of = np.repeat(np.arange(m), angles.size)
        self.radius = radii[self.segment_of]
        self.beta = np.tile(angles, m)
        self.convention = convention

    @classmethod
    def from_robot(cls, robot) -> NumpyPCC:
        """The same geometry as a ``tdcr.Robot`` (arc tendons, one angle set for all segments)."""
        segs = robot.segments
        if any(s.disks is not None for s in segs):
            raise ValueError("NumpyPCC: disk (chord) tendons are not implemented")
        angles = segs[0].tendon_angles
        if any(s.tendon_angles != angles for s in segs):
            raise ValueError("NumpyPCC: all segments must have the same tendon angles")
        return cls([s.length for s in segs], [s.tendon_radius for s in segs], angles, robot.convention)

    @property
    def n_segments(self) -> int:
        return self.ell.size

    def forward(self, q):
        return forward(self.ell, q, self.convention)

    def jacobian(self, q, kind: str = "hybrid"):
        return jacobian(self.ell, q, kind, self.convention)

    def tendon_lengths(self, q, reference: str = "segment"):
        return tendon_lengths(self.ell, q, self.segment_of, self.radius, self.beta, reference)

    def dcm_position(self, q, tip_velocity):
        jp = jacobian(self.ell, q, "hybrid", self.convention)[..., :3, :]
        return np.linalg.pinv(jp) @ np.asarray(tip_velocity)
