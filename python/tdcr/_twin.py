"""The torsion-free twin of a robot (ERRATA E17): the same segments in the torsion-free
convention, whose configuration [κ_i, ψ_i] with ψ_i = φ_1 + … + φ_i draws the same backbone as a
paper-convention robot's [κ_i, φ_i]. One conversion each way, the core's
(``Convention::to_torsion_free`` / ``from_torsion_free``: angles wrapped to (−π, π], a straight
segment φ = 0 and no roll), for the planners, the drawings and the MuJoCo bridge.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core


def twin(robot: Any) -> Any:
    """``robot`` itself if torsion-free, else the same segments in the torsion-free convention
    (of the same class: a :class:`tdcr.Robot` stays one)."""
    if robot.convention == "torsion_free":
        return robot
    return type(robot)(list(robot.segments), convention="torsion_free")


def _rows(fn: Any, q: Any, convention: str) -> np.ndarray:
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim == 1:
        return np.asarray(fn(arr, convention), dtype=np.float64)
    flat = arr.reshape(-1, arr.shape[-1])
    out = np.array([fn(row, convention) for row in flat], dtype=np.float64)
    return out.reshape(arr.shape)


def to_torsion_free(q: Any, convention: str) -> np.ndarray:
    """[κ_i, φ_i] rows (…, 2m) in ``convention`` → the twin's [κ_i, ψ_i] (rad; unchanged for
    ``"torsion_free"``)."""
    return _rows(_core._to_torsion_free, q, convention)


def from_torsion_free(qp: Any, convention: str) -> np.ndarray:
    """The twin's [κ_i, ψ_i] rows (…, 2m) → [κ_i, φ_i] in ``convention`` (paper:
    φ_i = ψ_i − ψ_{i−1} over the bent segments, wrapped to (−π, π]; a straight one gets 0)."""
    return _rows(_core._from_torsion_free, qp, convention)
