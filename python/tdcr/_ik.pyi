"""Type stubs of the IK / workspace functions that this branch adds to ``tdcr._core``.

These are private (the public API is ``tdcr.ik``, ``tdcr._workspace`` and ``tdcr._sweep``,
which are inline-typed). To be merged into ``_core.pyi``; until then this file documents
them. Units are SI: m, 1/m, rad.
"""
from typing import Any, Dict, Literal, Optional

import numpy as np
import numpy.typing as npt

from ._core import Robot

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

def _ik_solve(
    robot: Robot,
    target: ArrayLike,
    q0: Optional[ArrayLike] = None,
    *,
    task: Literal["position", "pose"] = "position",
    tol: float = 1e-6,
    max_iterations: int = 100,
    restarts: int = 8,
    seed: int = 0,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
) -> Dict[str, Any]:
    """IK of target (3,) / (4, 4) or a batch (N, 3) / (N, 4, 4): a dict with keys q,
    tendon_lengths, converged, iterations, position_error, orientation_error (the fields of
    tdcr.ik.IkResult)."""

def _workspace_sample(robot: Robot, samples: int, seed: int = 0) -> Dict[str, Array]:
    """Seeded workspace samples: q (N, 2m), points (N, 3), orientations (N, 3, 3),
    manipulability (N,), condition (N,)."""

def _manipulability(
    robot: Robot,
    q: ArrayLike,
    kind: Literal["position", "hybrid"] = "position",
    *,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
) -> Array:
    """[Yoshikawa measure, condition number] of the tip Jacobian (curvature coordinates),
    shape (2,) or (N, 2)."""
