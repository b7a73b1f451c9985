"""Plots of a sampled workspace (:func:`tdcr.workspace`). Matplotlib is imported lazily.

Headless-safe: without an ``ax`` a new ``matplotlib.figure.Figure`` is created directly (no
pyplot, no GUI backend), and nothing ever calls ``plt.show()``. Every function returns the
artist it drew, whose ``.axes`` and ``.figure`` give the rest. Units: m.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal, Optional, Union

import numpy as np
import numpy.typing as npt

from .._positional import legacy_positional

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.collections import PathCollection
    from mpl_toolkits.mplot3d import Axes3D

    from .._workspace import WorkspaceResult

__all__ = ["plot_workspace", "plot_workspace_slice"]

ColorBy = Optional[Literal["manipulability", "condition", "x", "y", "z"]]
_AXES = {"x": 0, "y": 1, "z": 2}


def _values(result: WorkspaceResult, color_by: Union[ColorBy, npt.ArrayLike]) -> Any:
    if color_by is None:
        return None
    if isinstance(color_by, str):
        if color_by == "manipulability":
            return np.asarray(result.manipulability)
        if color_by == "condition":
            # log10 so that near-singular samples do not flatten the colour scale
            c = np.asarray(result.condition, dtype=float)
            return np.log10(np.where(np.isfinite(c), c, np.nan))
        if color_by in _AXES:
            return np.asarray(result.points)[:, _AXES[color_by]]
        raise ValueError(
            f"color_by: expected 'manipulability', 'condition', 'x', 'y', 'z', None or an (N,) array, got {color_by!r}"
        )
    v = np.asarray(color_by, dtype=float)
    if v.shape != (len(result),):
        raise ValueError(f"color_by: expected shape ({len(result)},), got {v.shape}")
    return v


def _new_axes(projection: Optional[str]) -> Any:
    from matplotlib.figure import Figure

    fig = Figure()
    return fig.add_subplot(projection=projection) if projection else fig.add_subplot()


@legacy_positional(("color_by",))
def plot_workspace(
    result: WorkspaceResult,
    ax: Optional[Axes3D] = None,
    *,
    color_by: Union[ColorBy, npt.ArrayLike] = "manipulability",
    s: float = 1.0,
    **scatter_kwargs: Any,
) -> PathCollection:
    """3-D point cloud of the sampled tip positions (m).

    ``ax`` comes right after what is drawn, the other options by keyword (as in every
    ``plot_*`` function); ``plot_workspace(result, ax, color_by)`` still works and warns.

    Args:
        result: a :class:`tdcr.WorkspaceResult`.
        ax: a 3-D axes (``projection="3d"``); default a new headless Figure's.
        color_by: "manipulability" (Yoshikawa measure of the position Jacobian),
            "condition" (its log10 condition number), "x", "y", "z", an (N,) array, or None
            for a single colour.
        s: marker size (points²).
        **scatter_kwargs: passed to ``Axes.scatter`` (e.g. ``cmap``, ``alpha``).

    Returns:
        The scatter artist (a ``PathCollection``).
    """
    if ax is None:
        ax = _new_axes("3d")
    elif getattr(ax, "name", "") != "3d":
        raise ValueError("ax: plot_workspace needs a 3-D axes (projection='3d')")
    p = np.asarray(result.points)
    c = _values(result, color_by)
    kw = dict(s=s, **scatter_kwargs)
    if c is not None:
        kw.setdefault("c", c)
    art = ax.scatter(p[:, 0], p[:, 1], p[:, 2], **kw)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    try:
        ax.set_box_aspect((np.ptp(p[:, 0]) or 1, np.ptp(p[:, 1]) or 1, np.ptp(p[:, 2]) or 1))
    except (AttributeError, ValueError):  # pragma: no cover - old matplotlib
        pass
    return art


def _old_slice_order(args: tuple) -> bool:
    """plot_workspace_slice(result, axis, value, thickness, ax, color_by), the old order: the
    second argument is not an axes (an axis name, typically)."""
    return not (args[1] is None or (hasattr(args[1], "get_figure") and hasattr(args[1], "scatter")))


@legacy_positional(("axis", "value", "thickness", "ax", "color_by"), start=1, when=_old_slice_order)
def plot_workspace_slice(
    result: WorkspaceResult,
    ax: Optional[Axes] = None,
    *,
    axis: Literal["x", "y", "z"] = "y",
    value: float = 0.0,
    thickness: Optional[float] = None,
    color_by: Union[ColorBy, npt.ArrayLike] = "manipulability",
    s: float = 2.0,
    **scatter_kwargs: Any,
) -> PathCollection:
    """2-D scatter of the samples in the slab |p[axis] − value| ≤ thickness/2 (m).

    The points are projected onto the other two axes (for axis="y": x horizontal, z
    vertical), with equal aspect.

    ``ax`` comes right after what is drawn, the other options by keyword (as in every
    ``plot_*`` function): ``plot_workspace_slice(result, ax, axis="z", value=0.1)``. The old
    order ``plot_workspace_slice(result, axis, value, thickness, ax, color_by)`` still works
    (recognised by the second argument not being an axes) and warns.

    Args:
        result: a :class:`tdcr.WorkspaceResult`.
        ax: a 2-D axes; default a new headless Figure's.
        axis: normal of the slab.
        value: position of the slab (m).
        thickness: slab thickness (m); default 2% of the cloud's extent along ``axis``.
        color_by: as for :func:`plot_workspace`.
        s: marker size (points²).
        **scatter_kwargs: passed to ``Axes.scatter``.

    Returns:
        The scatter artist; it may hold no points if the slab misses the workspace.
    """
    if axis not in _AXES:
        raise ValueError(f"axis: expected 'x', 'y' or 'z', got {axis!r}")
    k = _AXES[axis]
    p = np.asarray(result.points)
    if thickness is None:
        thickness = 0.02 * (float(np.ptp(p[:, k])) or 1.0)
    if not (np.isfinite(thickness) and thickness > 0):
        raise ValueError(f"thickness: must be a positive length in m, got {thickness!r}")
    sel = np.abs(p[:, k] - value) <= 0.5 * thickness
    a, b = [i for i in range(3) if i != k]
    if ax is None:
        ax = _new_axes(None)
    c = _values(result, color_by)
    kw = dict(s=s, **scatter_kwargs)
    if c is not None:
        kw.setdefault("c", c[sel])
    art = ax.scatter(p[sel, a], p[sel, b], **kw)
    names = "xyz"
    ax.set_xlabel(f"{names[a]} (m)")
    ax.set_ylabel(f"{names[b]} (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{axis} = {value:g} ± {0.5 * thickness:.3g} m")
    return art
