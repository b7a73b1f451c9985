"""Argument checks shared by the Python layer: exceptions name the argument."""
from __future__ import annotations

from typing import Any

import numpy as np


def real_array(name: str, value: Any, unit: str = "SI units") -> np.ndarray:
    """``value`` as a new float64 array; TypeError naming ``name`` for complex, bool, string
    or object arrays that do not hold real numbers."""
    arr = np.asarray(value)
    if arr.dtype.kind == "O":
        try:
            arr = arr.astype(np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"{name}: expected real numbers ({unit}), got an object array") from None
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"{name}: expected real numbers ({unit}), got dtype {arr.dtype}")
    return np.array(arr, dtype=np.float64, copy=True)
