"""tdcr: kinematics and DCM motion planning of tendon-driven continuum robots.

Piecewise constant curvature, after Zhang et al. (see README for the corrected model and the
errata). Units are SI throughout: metres, 1/m, radians, seconds.

The compiled core lives in the private module ``tdcr._core``; this package re-exports it and
adds the Python layer (obstacles, plotting, MuJoCo bridge).
"""
from __future__ import annotations

from . import _core
from ._core import DEFAULT_TOLERANCE, Segment, to_curvature, to_kappa_phi
from ._robot import Robot
from .obstacles import Box, Capsule, Sphere

__all__ = [
    "DEFAULT_TOLERANCE",
    "Box",
    "Capsule",
    "Robot",
    "Segment",
    "Sphere",
    "to_curvature",
    "to_kappa_phi",
]

__version__ = "0.1.0"
