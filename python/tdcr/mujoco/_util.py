"""Shared helpers of :mod:`tdcr.mujoco`: the lazy mujoco import, read-only copies, angle and
frame conventions (ERRATA E17), and the circle fit of a segment's disk centres."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._twin import from_torsion_free, to_torsion_free

_INSTALL_HINT = "pip install 'tdcr[mujoco]'"


def import_mujoco() -> Any:
    """Imports and returns the :mod:`mujoco` module, checking that it is version 4.x.

    Raises:
        ImportError: mujoco is missing or not ``>=4,<5``; the message says how to install it.
    """
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - exercised by monkeypatching in tests
        raise ImportError(
            f"tdcr.mujoco needs the MuJoCo Python bindings (mujoco>=4,<5), which are not installed: {_INSTALL_HINT}"
        ) from exc
    version = getattr(mujoco, "__version__", "0")
    try:
        major = int(str(version).split(".")[0])
    except ValueError:
        major = -1
    if major != 4:
        raise ImportError(f"tdcr.mujoco needs mujoco>=4,<5, found mujoco {version}: {_INSTALL_HINT}")
    return mujoco


def _readonly(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr


def _rotation_angle(ra: np.ndarray, rb: np.ndarray) -> float:
    """Angle (rad) of the rotation raᵀ·rb, accurate near 0 and π."""
    r = ra.T @ rb
    s = 0.5 * math.sqrt((r[2, 1] - r[1, 2]) ** 2 + (r[0, 2] - r[2, 0]) ** 2 + (r[1, 0] - r[0, 1]) ** 2)
    c = 0.5 * (np.trace(r) - 1.0)
    return float(math.atan2(s, c))


def _circle_residual(points: np.ndarray) -> float:
    """Largest distance (m) of the points from their best-fit circle (or line, if straight)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        return 0.0
    c0 = p.mean(axis=0)
    x = p - c0
    _, sv, vt = np.linalg.svd(x, full_matrices=False)
    scale = max(sv[0], 1e-300)
    if sv[1] <= 1e-12 * scale:  # collinear: a straight segment
        u = vt[0]
        return float(np.max(np.linalg.norm(x - np.outer(x @ u, u), axis=1)))
    e1, e2, nrm = vt[0], vt[1], vt[2]
    out = x @ nrm
    u, v = x @ e1, x @ e2
    # algebraic (Kåsa) fit u² + v² + D u + E v + F = 0, then geometric residual
    amat = np.stack([u, v, np.ones_like(u)], axis=1)
    rhs = -(u * u + v * v)
    sol, *_ = np.linalg.lstsq(amat, rhs, rcond=None)
    cu, cv = -0.5 * sol[0], -0.5 * sol[1]
    r2 = cu * cu + cv * cv - sol[2]
    if not r2 > 0:
        return math.inf
    rad = math.sqrt(r2)
    inplane = np.hypot(u - cu, v - cv) - rad
    return float(np.max(np.hypot(inplane, out)))


def _to_physical(q: np.ndarray, convention: str) -> np.ndarray:
    """q in the robot's convention → torsion-free (physical) [κ_i, ψ_i] (ERRATA E17)."""
    return to_torsion_free(q, convention)


def _from_physical(qp: np.ndarray, convention: str) -> np.ndarray:
    """Torsion-free [κ_i, ψ_i] → the robot's convention (paper: φ_i = ψ_i − ψ_{i−1}).

    Angles are wrapped to (−π, π]; a straight segment gets φ = 0 (``Convention::from_torsion_free``
    in the Rust core).
    """
    return from_torsion_free(qp, convention)
