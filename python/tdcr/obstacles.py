"""Obstacle primitives for planning and plotting. Units are SI (metres).

Each obstacle is an immutable value. Distances to the robot are computed in the Rust core from
the backbone arcs and each segment's outer ``radius``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from ._validate import real_array, real_scalar

__all__ = ["Box", "Capsule", "Obstacle", "Sphere"]


def _real(name: str, value) -> np.ndarray:
    return real_array(name, value, "metres")


def _vec3(name: str, value) -> np.ndarray:
    arr = _real(name, value)
    if arr.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,) in metres, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _positive(name: str, value) -> float:
    return real_scalar(name, value, unit="m", gt=0.0)


@dataclass(frozen=True)
class Sphere:
    """A sphere with ``center`` (3,) and ``radius`` (m)."""

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3("center", self.center))
        object.__setattr__(self, "radius", _positive("radius", self.radius))


@dataclass(frozen=True)
class Capsule:
    """A capsule: the points within ``radius`` (m) of the segment from ``a`` to ``b`` (3,)."""

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _vec3("a", self.a))
        object.__setattr__(self, "b", _vec3("b", self.b))
        object.__setattr__(self, "radius", _positive("radius", self.radius))


@dataclass(frozen=True)
class Box:
    """An oriented box: ``center`` (3,), ``half_extents`` (3,) in metres, and ``rotation``
    (3, 3), the box axes as columns in the base frame (identity when None)."""

    center: np.ndarray
    half_extents: np.ndarray
    rotation: Optional[np.ndarray] = field(default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3("center", self.center))
        h = _vec3("half_extents", self.half_extents)
        if np.any(h <= 0):
            raise ValueError(f"half_extents: must be positive (m), got {h.tolist()}")
        object.__setattr__(self, "half_extents", h)
        r = np.eye(3) if self.rotation is None else _real("rotation", self.rotation)
        if r.shape != (3, 3) or not np.all(np.isfinite(r)):
            raise ValueError(f"rotation: expected a finite (3, 3) rotation matrix, got shape {r.shape}")
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
            raise ValueError("rotation: must be orthonormal with det +1")
        r.setflags(write=False)
        object.__setattr__(self, "rotation", r)


Obstacle = Union[Sphere, Capsule, Box]
