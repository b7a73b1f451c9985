"""MuJoCo MJCF export of a tendon-driven continuum robot: a re-export of :mod:`tdcr.mujoco.mjcf`.

``tdcr.mjcf`` stays importable (and does not import mujoco); the code lives in
:mod:`tdcr.mujoco.mjcf`, whose docstring documents the model and the element names.
"""

from __future__ import annotations

from .mujoco.mjcf import *  # noqa: F403
from .mujoco.mjcf import (  # noqa: F401  (used by callers of old paths)
    __all__,
    _per_segment,
    disk_counts,
)
