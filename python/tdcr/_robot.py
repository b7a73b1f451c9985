"""The public Robot class: the compiled core's Robot plus Python-side conveniences."""
from __future__ import annotations

from typing import Any, Optional

from . import _core

__all__ = ["Robot"]


class Robot(_core.Robot):
    __doc__ = _core.Robot.__doc__
    __slots__ = ()
    __module__ = "tdcr"

    def to_mjcf(self, disks_per_segment: Optional[int] = None, **kwargs: Any) -> str:
        """MuJoCo MJCF XML of this robot as a disk chain with spatial tendons.

        ``disks_per_segment=None`` uses each segment's ``disks`` (10 where unset). See
        :func:`tdcr.mjcf.to_mjcf` for the arguments. Does not need mujoco installed.
        """
        from .mjcf import to_mjcf

        return to_mjcf(self, disks_per_segment=disks_per_segment, **kwargs)
