"""Matplotlib drawings of tendon-driven continuum robots, of DCM plans and of workspaces.

Everything works on a headless backend (Agg) and never calls ``plt.show()``: each function
returns the matplotlib objects it made, in a small frozen result. Lengths in m, angles in rad
(degrees on the metrics' orientation axis), time in s.

- :func:`plot_robot`: backbone tube (or line), spacer disks, tendons through their holes and
  the segment-end frames Σ0 … Σm.
- :func:`plot_obstacles`: :class:`~tdcr.Sphere`, :class:`~tdcr.Capsule` and
  :class:`~tdcr.Box` as shaded surfaces.
- :func:`plot_plan`: snapshots of a plan (:func:`tdcr.plan_dcm`), its tip path and target.
- :func:`plot_metrics`: tip error, clearance and the DCM scale factors α over time (only the
  panels the plan has data for; see :func:`metrics_panels`).
- :func:`animate_plan`: a GIF (pillow) or MP4 (ffmpeg) of a plan, frames subsampled.
- :func:`interactive`: sliders per κ and φ, or per tendon length, in Jupyter
  (needs ``pip install 'tdcr[interactive]'``).
- :func:`plot_workspace`, :func:`plot_workspace_slice`: a sampled workspace
  (:func:`tdcr.workspace`).
- ``plot_comparison``: :func:`tdcr.mujoco.plot_comparison`, tdcr against MuJoCo (loaded on first
  use).

**Arguments.** Every function that draws into matplotlib axes takes what it draws first
(``plot_robot(robot, q, ...)``, ``plot_plan(plan, ...)``, ``plot_obstacles(obstacles, ...)``,
``plot_workspace(result, ...)``, ``plot_comparison(report, ...)``), then the axes to draw on,
``ax`` (``axes``, a sequence, for :func:`plot_metrics`), default None for a new figure; every
other option is keyword-only, and so is ``figure`` wherever it is taken. Functions that make
their own figure (:func:`animate_plan`, :func:`interactive`, ``ExecutionReport.plot``,
:mod:`tdcr.viz`) take no ``ax``. :func:`set_axes_equal` acts on an axes and takes it first.
Calls in an older argument order (``plot_plan(plan, times, ax)``,
``plot_workspace_slice(result, "z", 0.1)``, ``plot_workspace(result, ax, "condition")``,
``report.plot(times)``) still work and raise a ``DeprecationWarning``.

The modules: :mod:`tdcr.plot.geometry` (sample points, axes helpers), :mod:`tdcr.plot.static`,
:mod:`tdcr.plot.animation`, :mod:`tdcr.plot.widgets` and :mod:`tdcr.plot.workspace`.
"""

from __future__ import annotations

from typing import Any

try:
    import matplotlib  # noqa: F401  (the submodules need it; say how to get it)
except ImportError as exc:
    raise ImportError("tdcr.plot needs matplotlib (and pillow for GIFs): pip install 'tdcr[plot]'") from exc

from .animation import AnimationResult, animate_plan
from .geometry import set_axes_equal
from .static import (
    MetricsArtists,
    ObstacleArtists,
    PlanArtists,
    RobotArtists,
    metrics_panels,
    plot_metrics,
    plot_obstacles,
    plot_plan,
    plot_robot,
)
from .widgets import InteractiveView, interactive
from .workspace import plot_workspace, plot_workspace_slice

__all__ = [
    "AnimationResult",
    "InteractiveView",
    "MetricsArtists",
    "ObstacleArtists",
    "PlanArtists",
    "RobotArtists",
    "animate_plan",
    "interactive",
    "metrics_panels",
    "plot_comparison",
    "plot_metrics",
    "plot_obstacles",
    "plot_plan",
    "plot_robot",
    "plot_workspace",
    "plot_workspace_slice",
    "set_axes_equal",
]


def __getattr__(name: str) -> Any:
    # plot_comparison lives with the MuJoCo bridge; import it (and mujoco) only when asked for.
    if name == "plot_comparison":
        from ..mujoco import plot_comparison

        return plot_comparison
    raise AttributeError(f"module 'tdcr.plot' has no attribute {name!r}")
