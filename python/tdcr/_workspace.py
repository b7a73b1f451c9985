"""Reachable workspace and manipulability (sampling and Jacobians in the Rust core).

Exposed as ``tdcr.workspace`` and ``tdcr.manipulability``. Units are SI: m, 1/m, rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Union

import numpy as np
import numpy.typing as npt

from . import _core
from ._validate import integer

#: Largest number of float64 values in one result (2**28, 2 GiB): the core refuses a
#: ``samples`` count whose result would be larger, naming it (``MAX_RESULT_VALUES`` in
#: src/workspace.rs).
_MAX_RESULT_VALUES = 1 << 28

if TYPE_CHECKING:  # pragma: no cover
    from ._core import Robot

__all__ = ["ManipulabilityResult", "WorkspaceResult", "manipulability", "workspace"]

Coordinates = Literal["kappa_phi", "curvature"]


def _readonly(*arrays: object) -> None:
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)


@dataclass(frozen=True, eq=False)
class WorkspaceResult:
    """Sampled tip poses of a robot (immutable, picklable).

    Attributes:
        q: (N, 2m) sampled configurations, kappa_phi ([κ1, φ1, …], 1/m and rad).
        points: (N, 3) tip positions (m), base frame.
        orientations: (N, 3, 3) tip rotations (torsion-free frame).
        manipulability: (N,) Yoshikawa measure √det(J Jᵀ) of the 3 × 2m tip position
            Jacobian with respect to the curvature coordinates (m², as J is in m per 1/m).
        condition: (N,) condition number σ_max/σ_min of that Jacobian (∞ if singular).
        seed: the seed used.
    """

    q: npt.NDArray[np.float64]
    points: npt.NDArray[np.float64]
    orientations: npt.NDArray[np.float64]
    manipulability: npt.NDArray[np.float64]
    condition: npt.NDArray[np.float64]
    seed: int

    def __post_init__(self) -> None:
        _readonly(self.q, self.points, self.orientations, self.manipulability, self.condition)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()


@dataclass(frozen=True, eq=False)
class ManipulabilityResult:
    """Yoshikawa measure and condition number (floats, or (N,) arrays for a batch).

    Attributes:
        yoshikawa: √det(J Jᵀ); 0 when J has more rows than columns (e.g. the 6 × 4 hybrid
            Jacobian of a 2-segment robot) or is rank-deficient.
        condition: σ_max/σ_min over the min(rows, cols) singular values; ∞ if rank-deficient.

    Rank-deficient includes numerically: a singular value σ ≤ max(rows, cols)·ε·σ_max has no
    significant digit, so it counts as 0 (numpy's ``matrix_rank`` rule); the condition
    number is therefore finite only below 1/(max(rows, cols)·ε).
    """

    yoshikawa: Union[float, npt.NDArray[np.float64]]
    condition: Union[float, npt.NDArray[np.float64]]

    def __post_init__(self) -> None:
        _readonly(self.yoshikawa, self.condition)

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()


def workspace(robot: Robot, samples: int = 10_000, seed: int = 0) -> WorkspaceResult:
    """Samples the reachable tip workspace.

    Each segment's curvature vector (κx, κy) is drawn uniformly over its admissible disk
    |κ| ≤ K (``Robot`` curvature limits: ``max_curvature``, the bend limit ``max_bend``/ℓ,
    default |κℓ| ≤ π, and the tendons' κR < 1), from a
    counter-based generator: sample i depends only on (seed, i), so the result does not
    depend on the number of threads. Sampling and forward kinematics run in Rust in parallel
    with the GIL released.

    The tip poses are those of the torsion-free frame (for a paper-convention robot the
    positions are the same, the frames differ by a roll about the tip tangent, ERRATA E17).

    Args:
        robot: the robot.
        samples: number of configurations N ≥ 1; at most 2**28 values in all
            (N · (2m + 14) ≤ 2**28, 2 GiB), larger counts are refused up front.
        seed: generator seed.

    Returns:
        A :class:`WorkspaceResult`.
    """
    if seed is None:
        raise TypeError("seed: expected a non-negative integer, got None")
    n = integer("samples", samples, ge=1)
    if n > _MAX_RESULT_VALUES:
        # beyond any result the core accepts (it checks the exact size below this)
        raise ValueError(
            f"samples: {n} samples exceed the bound of {_MAX_RESULT_VALUES} values (2 GiB) "
            "per result; split the work into smaller calls"
        )
    d = _core._workspace_sample(robot, n, seed)
    return WorkspaceResult(seed=int(seed), **d)


def manipulability(
    robot: Robot,
    q: npt.ArrayLike,
    kind: Literal["position", "hybrid"] = "position",
    *,
    coordinates: Coordinates = "kappa_phi",
) -> ManipulabilityResult:
    """Yoshikawa measure and condition number of the tip Jacobian at ``q``.

    The Jacobian is always taken with respect to the curvature coordinates [κx1, κy1, …]
    (ERRATA D1), whatever ``coordinates`` q is given in: in (κ, φ) every straight segment
    would make it singular (S1), which says nothing about the robot.

    Args:
        robot: the robot.
        q: (2m,) or a batch (N, 2m), in ``coordinates``.
        kind: "position": the 3 × 2m tip position Jacobian (m per 1/m); "hybrid": the
            6 × 2m hybrid Jacobian [ṗ; ω] (mixed units: rows in m and rad per 1/m).
        coordinates: of ``q``.

    Returns:
        A :class:`ManipulabilityResult` (floats, or (N,) arrays for a batch).

    Raises:
        ValueError: naming ``q`` for a bad q, a non-finite Jacobian, or a Yoshikawa measure
            beyond the float range; naming ``kind`` or ``coordinates`` for an unknown option.
    """
    out = _core._manipulability(robot, q, kind, coordinates=coordinates)
    if out.ndim == 1:
        return ManipulabilityResult(yoshikawa=float(out[0]), condition=float(out[1]))
    return ManipulabilityResult(yoshikawa=np.ascontiguousarray(out[:, 0]), condition=np.ascontiguousarray(out[:, 1]))
