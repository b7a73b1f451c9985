"""The public Robot class: the compiled core's Robot plus Python-side conveniences."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

from . import _core

if TYPE_CHECKING:  # pragma: no cover
    from .ik import IkResult
    from .statics import StaticsResult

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

    def inverse_kinematics(
        self,
        target: Any,
        q0: Any = None,
        *,
        task: str = "position",
        tol: float = 1e-6,
        max_iterations: int = 100,
        restarts: int = 8,
        seed: int = 0,
        coordinates: str = "kappa_phi",
    ) -> "IkResult":
        """Configuration(s) that put the tip at ``target`` (SI units); see
        :func:`tdcr.ik.inverse_kinematics` for the arguments.

        ``target`` is a position (3,) in m or a pose (4, 4); a leading batch axis solves many
        targets in parallel. Returns a frozen :class:`tdcr.ik.IkResult` with ``q`` (default
        kappa_phi), base-referenced ``tendon_lengths`` (m), ``converged``, ``iterations``,
        ``position_error`` (m) and ``orientation_error`` (rad). Unreachable targets return
        ``converged=False``; bad targets raise ValueError naming ``target``.
        """
        from .ik import inverse_kinematics

        return inverse_kinematics(
            self,
            target,
            q0,
            task=task,  # type: ignore[arg-type]
            tol=tol,
            max_iterations=max_iterations,
            restarts=restarts,
            seed=seed,
            coordinates=coordinates,  # type: ignore[arg-type]
        )

    def statics(
        self,
        tensions: Any,
        *,
        disks_per_segment: Union[int, Sequence[int], None] = None,
        bending_stiffness: Union[float, Sequence[float]] = 0.01,
        disk_mass: Union[float, Sequence[float]] = 1e-3,
        gravity: Any = None,
        tip_force: Any = None,
        tip_moment: Any = None,
        q0: Any = None,
        tolerance: float = 1e-10,
        max_iterations: int = 50,
    ) -> "StaticsResult":
        """Static equilibrium of this robot's disk chain (the model of :meth:`to_mjcf`) under
        tendon pulls ``tensions`` (N), gravity (m/s², a base-frame 3-vector) and a tip force
        (N) and moment (N·m) at the end disk; see :func:`tdcr.statics.statics`.

        Returns a frozen :class:`tdcr.statics.StaticsResult`: ``disk_frames``, the best-fit
        ``q`` per segment, ``tendon_lengths`` (m, base-referenced), ``tip_pose``,
        ``converged``/``reason`` (False for a buckled equilibrium or no convergence),
        ``min_stiffness_eigenvalue`` and the compliance ``tip_jacobian`` (6, n_tendons).
        """
        from .statics import statics

        return statics(
            self,
            tensions,
            disks_per_segment=disks_per_segment,
            bending_stiffness=bending_stiffness,
            disk_mass=disk_mass,
            gravity=gravity,
            tip_force=tip_force,
            tip_moment=tip_moment,
            q0=q0,
            tolerance=tolerance,
            max_iterations=max_iterations,
        )
