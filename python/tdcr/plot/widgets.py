"""Jupyter widgets: a robot drawing with sliders per κ and φ, or per tendon length.

Needs ``pip install 'tdcr[interactive]'`` (ipywidgets).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, List, Optional, Tuple

import matplotlib.pyplot as plt
import numpy as np

from .._robot import Robot
from .geometry import _check_q, set_axes_equal
from .static import RobotArtists, plot_robot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["InteractiveView", "interactive"]

# --------------------------------------------------------------------------------------------
# Jupyter
# --------------------------------------------------------------------------------------------


def _kappa_limit(seg: Any) -> float:
    lim = min(math.pi / seg.length, 0.95 / seg.tendon_radius)
    if seg.max_curvature is not None:
        lim = min(lim, float(seg.max_curvature))
    return lim


class InteractiveView:
    """A live robot drawing with sliders, from :func:`interactive`. Displaying it in Jupyter
    shows ``widget``; moving a slider redraws ``artists`` at the new configuration."""

    def __init__(
        self,
        robot: Robot,
        mode: str,
        widget: Any,
        sliders: Tuple[Any, ...],
        artists: RobotArtists,
        status: Any,
        image: Any,
        q: np.ndarray,
        dpi: float = 80.0,
    ) -> None:
        self._robot = robot
        self._mode = mode
        self._widget = widget
        self._sliders = sliders
        self._artists = artists
        self._status = status
        self._image = image
        self._dpi = dpi
        self._q = q

    @property
    def robot(self) -> Robot:
        """The robot drawn."""
        return self._robot

    @property
    def mode(self) -> str:
        """ "config" (sliders per κ, φ) or "tendons" (sliders per tendon length)."""
        return self._mode

    @property
    def widget(self) -> Any:
        """The ipywidgets box (sliders, status line, figure: the ipympl canvas or an Image)."""
        return self._widget

    @property
    def sliders(self) -> Tuple[Any, ...]:
        """The ``FloatSlider`` widgets, in q order or in tendon order."""
        return self._sliders

    @property
    def artists(self) -> RobotArtists:
        """The robot's artists (see :class:`RobotArtists`)."""
        return self._artists

    @property
    def figure(self) -> Figure:
        """The matplotlib figure."""
        return self._artists.ax.figure  # a Figure: interactive() made it

    @property
    def q(self) -> np.ndarray:
        """The configuration shown now (2m,), 1/m and rad."""
        return self._q.copy()

    @property
    def status(self) -> str:
        """The status line (tendon mode: how far the lengths are from admissible)."""
        return str(self._status.value)

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self._widget)

    def _refresh(self) -> None:
        import ipywidgets as widgets

        fig = self.figure
        if isinstance(fig.canvas, widgets.DOMWidget):  # ipympl: the canvas is live
            fig.canvas.draw_idle()
            return
        # Any other backend (inline, Agg): render a PNG into the Image widget. No Output
        # widget capture and no display() calls, so it also works outside a live front end.
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=self._dpi)
        self._image.value = buf.getvalue()

    def _on_change(self, _change: Any = None) -> None:
        values = np.array([s.value for s in self._sliders], dtype=float)
        if self._mode == "config":
            self._q = values
            self._status.value = ""
        else:
            try:
                self._q = np.asarray(self._robot.configuration(values, "segment"), dtype=float)
                self._status.value = "lengths admissible"
            except ValueError:
                try:
                    self._q = np.asarray(self._robot.configuration(values, "segment", tolerance=1.0), dtype=float)
                    self._status.value = (
                        "lengths not admissible (an inextensible segment "
                        "keeps the mean tendon length, ERRATA S8): showing "
                        "the least-squares fit"
                    )
                except ValueError as exc:
                    self._status.value = f"no configuration: {exc}"
                    return
        self._artists.update(self._q)
        self._refresh()


def interactive(
    robot: Robot,
    mode: str = "config",
    *,
    q0: Optional[Any] = None,
    continuous_update: bool = True,
    figsize: Tuple[float, float] = (6.0, 6.0),
    dpi: float = 80.0,
    **plot_kwargs: Any,
) -> InteractiveView:
    """A robot drawing with sliders, redrawn live, for Jupyter notebooks.

    mode="config": one slider per κ_i (1/m, ±min(π/ℓ, 0.95/R, max_curvature)) and per φ_i
    (rad, ±π). mode="tendons": one slider per tendon length inside its segment (m,
    reference="segment"), the configuration from :meth:`tdcr.Robot.configuration`; lengths
    that no inextensible robot produces are shown as their least-squares fit, with a status
    line. With ipympl (``%matplotlib widget``) the canvas is redrawn in place; with any other
    backend (inline) the figure is rendered as a PNG into an ``ipywidgets.Image``.

    Args:
        robot: the :class:`~tdcr.Robot`.
        mode: "config" or "tendons".
        q0: initial configuration (2m,), default straight.
        continuous_update: redraw while a slider is dragged, not only on release.
        figsize: figure size in inches.
        dpi: resolution of the PNG (dots per inch) without ipympl.
        plot_kwargs: :func:`plot_robot` arguments.

    Returns:
        :class:`InteractiveView`; display it (last expression of a cell) to show it.

    Raises:
        ImportError: without ipywidgets (``pip install 'tdcr[interactive]'``).
    """
    try:
        import ipywidgets as widgets
    except ImportError as exc:
        raise ImportError("tdcr.plot.interactive needs ipywidgets: pip install 'tdcr[interactive]'") from exc
    if mode not in ("config", "tendons"):
        raise ValueError(f"mode: expected 'config' or 'tendons', got {mode!r}")
    q = np.zeros(robot.n_config) if q0 is None else _check_q(robot, q0)
    was_interactive = plt.isinteractive()
    plt.ioff()
    try:
        fig = plt.figure(figsize=figsize)
        ax = fig.add_subplot(projection="3d")
    finally:
        if was_interactive:
            plt.ion()
    art = plot_robot(robot, q, ax, equal=False, **plot_kwargs)
    # Fixed limits that contain every pose: a sphere of the total length about the base.
    L = robot.total_length
    set_axes_equal(ax, (-L, -L, -0.2 * L), (L, L, 1.05 * L), pad=0.0)
    style = {"description_width": "initial"}
    layout = widgets.Layout(width="95%")
    sliders: List[Any] = []
    if mode == "config":
        for i, seg in enumerate(robot.segments):
            lim = _kappa_limit(seg)
            sliders.append(
                widgets.FloatSlider(
                    value=float(np.clip(q[2 * i], -lim, lim)),
                    min=-lim,
                    max=lim,
                    step=lim / 200,
                    description=f"κ{i + 1} [1/m]",
                    continuous_update=continuous_update,
                    readout_format=".2f",
                    style=style,
                    layout=layout,
                )
            )
            sliders.append(
                widgets.FloatSlider(
                    value=float(np.clip(q[2 * i + 1], -math.pi, math.pi)),
                    min=-math.pi,
                    max=math.pi,
                    step=math.pi / 180,
                    description=f"φ{i + 1} [rad]",
                    continuous_update=continuous_update,
                    readout_format=".2f",
                    style=style,
                    layout=layout,
                )
            )
    else:
        lengths = np.asarray(robot.tendon_lengths(q, "segment"), dtype=float)
        j = 0
        for i, seg in enumerate(robot.segments):
            span = seg.tendon_radius * _kappa_limit(seg) * seg.length
            for b in range(seg.n_tendons):
                sliders.append(
                    widgets.FloatSlider(
                        value=float(lengths[j]),
                        min=seg.length - span,
                        max=seg.length + span,
                        step=span / 400,
                        description=f"l{i + 1}.{b + 1} [m]",
                        continuous_update=continuous_update,
                        readout_format=".4f",
                        style=style,
                        layout=layout,
                    )
                )
                j += 1
    status = widgets.Label(value="")
    image = widgets.Image(format="png")
    canvas_is_widget = isinstance(fig.canvas, widgets.DOMWidget)
    box = widgets.VBox(list(sliders) + [status, fig.canvas if canvas_is_widget else image])
    view = InteractiveView(robot, mode, box, tuple(sliders), art, status, image, q, dpi=dpi)
    for s in sliders:
        s.observe(view._on_change, names="value")
    if not canvas_is_widget:
        plt.close(fig)  # shown as the Image widget, not by the inline backend
    view._on_change()
    return view
