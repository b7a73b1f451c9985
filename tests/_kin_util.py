"""Shared helpers for the kinematics, tendon and reference tests (not a test module).

Everything here is independent of the code under test: finite differences, vee maps, angle
wrapping and generators of configurations that hit the special cases of ERRATA E3 and S1–S9.
"""

from __future__ import annotations

import math

import numpy as np

CONVENTIONS = ("torsion_free", "paper")
COORDINATES = ("kappa_phi", "curvature")
KINDS = ("spatial", "body", "hybrid")
REFERENCES = ("segment", "base")

#: Segment lengths (m), tendon radii (m) and disk counts of the mixed test robot.
LENGTHS = (0.2, 0.15, 0.25)
RADII = (0.015, 0.012, 0.01)
DISKS = (10, 7, 5)


def vee3(m: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


def twist(kind: str, t: np.ndarray, dt: np.ndarray) -> np.ndarray:
    """Twist [v; ω] of the frame derivative dt at t, in the requested kind."""
    if kind == "spatial":
        x = dt @ np.linalg.inv(t)
        return np.concatenate([x[:3, 3], vee3(x[:3, :3])])
    if kind == "body":
        x = np.linalg.inv(t) @ dt
        return np.concatenate([x[:3, 3], vee3(x[:3, :3])])
    return np.concatenate([dt[:3, 3], vee3(dt[:3, :3] @ t[:3, :3].T)])


def fd_frame_derivatives(frame, q: np.ndarray, h: float = 1e-6) -> list:
    """Central differences of a 4 × 4 frame function, one per entry of q."""
    out = []
    for j in range(q.size):
        e = np.zeros_like(q)
        e[j] = h
        out.append((frame(q + e) - frame(q - e)) / (2.0 * h))
    return out


def fd_jacobians(frame, q: np.ndarray, h: float = 1e-6) -> dict:
    """All three Jacobian kinds (6 × n) of `frame` at q by central differences."""
    t = frame(q)
    ders = fd_frame_derivatives(frame, q, h)
    return {k: np.column_stack([twist(k, t, d) for d in ders]) for k in KINDS}


def fd_vector_jacobian(fun, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of a vector function."""
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2.0 * h))
    return np.column_stack(cols)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| relative to max(|b|, tiny)."""
    scale = max(float(np.max(np.abs(b))), 1e-300)
    return float(np.max(np.abs(a - b))) / scale


def wrap(angle):
    """Angle difference mapped to (−π, π]."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def q_diff(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """qa − qb in kappa_phi coordinates with φ compared modulo 2π."""
    d = np.array(qa, dtype=float) - np.array(qb, dtype=float)
    d[..., 1::2] = wrap(d[..., 1::2])
    return d


def special_thetas() -> list:
    """Bend angles t = κℓ at the special points: straight, tiny, both sides of the series
    cut-offs (ERRATA E3 says ≈ 0.2; the core switches at 1), and near 2π."""
    out = [0.0, 1e-12, -1e-12, 1e-9, 3e-9, -5e-9, 1e-8, 1e-6, 1e-4]
    for c in (0.2, 0.5, 1.0, 2.0):
        for d in (0.0, 1e-12, 1e-9, 1e-6, 1e-3):
            out += [c - d, c + d, -(c + d)]
    out += [math.pi, 2 * math.pi - 1e-9, 2 * math.pi - 1e-3, 2 * math.pi, 2 * math.pi + 1e-6, -2 * math.pi + 1e-7]
    return out


def random_configurations(
    rng: np.random.Generator,
    lengths,
    n: int,
    special_fraction: float = 0.5,
    signed: bool = True,
    theta_max: float = 2 * math.pi + 0.5,
) -> np.ndarray:
    """n kappa_phi configurations; each segment's bend t = κℓ is special with the given
    probability, else uniform in [−theta_max, theta_max] (or [0, theta_max] unsigned)."""
    lengths = np.asarray(lengths, dtype=float)
    m = lengths.size
    specials = special_thetas()
    qs = np.empty((n, 2 * m))
    for r in range(n):
        for i in range(m):
            if rng.random() < special_fraction:
                t = specials[rng.integers(len(specials))]
            else:
                t = rng.uniform(-theta_max, theta_max)
            if not signed:
                t = abs(t)
            qs[r, 2 * i] = t / lengths[i]
            qs[r, 2 * i + 1] = (
                rng.uniform(-math.pi, math.pi) if rng.random() > 0.1 else rng.choice([0.0, math.pi, -math.pi / 2, 7.0])
            )
    return qs


def rz(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    t = np.eye(4)
    t[:2, :2] = [[c, -s], [s, c]]
    return t
