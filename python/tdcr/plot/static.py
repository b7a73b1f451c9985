"""Static drawings: a robot, obstacles, snapshots of a plan and a plan's metrics over time.

Everything draws on 3-D axes with an equal aspect ratio and SI units on the axis labels
(metres), except :func:`plot_metrics` (2-D panels against time in s). Nothing calls
``plt.show()``: each function returns the matplotlib objects it made, in a small frozen result.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d import Axes3D  # also registers the 3-D projection
from mpl_toolkits.mplot3d.art3d import Line3D, Poly3DCollection

from .._positional import legacy_positional
from .._robot import Robot
from ..obstacles import Box, Capsule, Sphere
from .geometry import (
    _AXIS_COLORS,
    ColorLike,
    Obstacle,
    _check_q,
    _geometry_points,
    _grow_bounds,
    _new_axes3d,
    _obstacle_mesh,
    _plan_q,
    _plan_tip,
    _RobotGeometry,
    _segment_colors,
    _shade,
    set_axes_equal,
)

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure, SubFigure
    from matplotlib.lines import Line2D

__all__ = [
    "MetricsArtists",
    "ObstacleArtists",
    "PlanArtists",
    "RobotArtists",
    "metrics_panels",
    "plot_metrics",
    "plot_obstacles",
    "plot_plan",
    "plot_robot",
]

# --------------------------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObstacleArtists:
    """What :func:`plot_obstacles` drew: one ``Poly3DCollection`` per obstacle."""

    ax: Axes3D
    surfaces: Tuple[Poly3DCollection, ...]
    obstacles: Tuple[Obstacle, ...]

    @property
    def figure(self) -> Union[Figure, SubFigure]:
        """The figure (or subfigure) of ``ax``."""
        return self.ax.figure

    @property
    def artists(self) -> Tuple[Any, ...]:
        """Every matplotlib artist drawn."""
        return tuple(self.surfaces)


@dataclass(frozen=True)
class RobotArtists:
    """What :func:`plot_robot` drew, by part; :meth:`update` redraws it at another q.

    ``backbone`` holds one artist per segment: a ``Poly3DCollection`` tube when the segment has
    a radius and ``tube=True``, else a ``Line3D``. ``disks`` holds one ``Poly3DCollection`` per
    segment, the first including the base disk. ``tendons`` holds one ``Line3D`` per tendon in
    the robot's tendon order. ``frames`` holds one triad of ``Line3D`` (x red, y green,
    z blue) per frame Σ0 … Σm. Parts that were switched off are empty tuples.
    """

    ax: Axes3D
    robot: Robot
    q: np.ndarray
    backbone: Tuple[Any, ...]
    disks: Tuple[Poly3DCollection, ...]
    tendons: Tuple[Line3D, ...]
    frames: Tuple[Tuple[Line3D, Line3D, Line3D], ...]
    obstacles: Optional[ObstacleArtists] = None
    _geometry: Optional[_RobotGeometry] = field(default=None, repr=False, compare=False)
    _style: Dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def figure(self) -> Union[Figure, SubFigure]:
        """The figure (or subfigure) of ``ax``."""
        return self.ax.figure

    @property
    def artists(self) -> Tuple[Any, ...]:
        """Every matplotlib artist drawn (robot parts, then obstacles)."""
        obs = self.obstacles.artists if self.obstacles is not None else ()
        return (
            tuple(self.backbone)
            + tuple(self.disks)
            + tuple(self.tendons)
            + tuple(line for triad in self.frames for line in triad)
            + tuple(obs)
        )

    def points(self, q: Optional[np.ndarray] = None) -> np.ndarray:
        """Every drawn robot vertex (N, 3) in m at ``q`` (default: the drawn q)."""
        assert self._geometry is not None
        q = self.q if q is None else _check_q(self.robot, q)
        return _geometry_points(self._geometry.compute(q))

    def update(self, q: Any) -> None:
        """Move every robot artist to configuration ``q`` (2m,) in place (limits unchanged).

        The frozen record keeps the ``q`` it was drawn with; the artists show the new one.
        """
        assert self._geometry is not None
        q = _check_q(self.robot, q)
        geo = self._geometry.compute(q)
        st = self._style
        for i, art in enumerate(self.backbone):
            if isinstance(art, Poly3DCollection):
                art.set_verts(geo["tube"][i])
                art.set_facecolor(_shade(geo["tube_normals"][i], st["colors"][i], st["tube_alpha"]))
            else:
                c = geo["centerline"][i]
                art.set_data_3d(c[:, 0], c[:, 1], c[:, 2])
        for i, art in enumerate(self.disks):
            art.set_verts(geo["disks"][i])
        for i, art in enumerate(self.tendons):
            t = geo["tendons"][i]
            art.set_data_3d(t[:, 0], t[:, 1], t[:, 2])
        for k, triad in enumerate(self.frames):
            for a, line in enumerate(triad):
                seg = geo["frames"][k, a]
                line.set_data_3d(seg[:, 0], seg[:, 1], seg[:, 2])


@dataclass(frozen=True)
class PlanArtists:
    """What :func:`plot_plan` drew: robot snapshots, tip path, target, characteristic
    points' paths and obstacles. ``indices``/``times`` (s) are the snapshot steps."""

    ax: Axes3D
    snapshots: Tuple[RobotArtists, ...]
    tip_path: Line3D
    target: Optional[Line3D]
    points: Tuple[Line3D, ...]
    obstacles: Optional[ObstacleArtists]
    indices: np.ndarray
    times: np.ndarray

    @property
    def figure(self) -> Union[Figure, SubFigure]:
        """The figure (or subfigure) of ``ax``."""
        return self.ax.figure

    @property
    def artists(self) -> Tuple[Any, ...]:
        """Every matplotlib artist drawn."""
        out: Tuple[Any, ...] = ()
        for s in self.snapshots:
            out += tuple(s.backbone) + tuple(s.disks) + tuple(s.tendons)
            out += tuple(line for triad in s.frames for line in triad)
        out += (self.tip_path,) + ((self.target,) if self.target is not None else ())
        out += tuple(self.points)
        if self.obstacles is not None:
            out += self.obstacles.artists
        return out


@dataclass(frozen=True)
class MetricsArtists:
    """What :func:`plot_metrics` drew: the axes, one per panel named in ``panels``
    ("tip_error", then "clearance" and "alphas" when the plan has them), the twin axis of
    the orientation error (None for a position task), and the lines by name:
    "tip_position_error", "tip_orientation_error", "clearance", "alphas" (empty tuples for
    what the plan does not have)."""

    figure: Union[Figure, SubFigure]
    axes: Tuple[Axes, ...]
    panels: Tuple[str, ...]
    orientation_axis: Optional[Axes]
    lines: Dict[str, Tuple[Line2D, ...]]


def plot_obstacles(
    obstacles: Union[Obstacle, Sequence[Obstacle]],
    ax: Optional[Axes3D] = None,
    *,
    color: ColorLike = "0.6",
    alpha: float = 0.45,
    resolution: int = 24,
    edgecolor: ColorLike = "none",
    equal: bool = True,
) -> ObstacleArtists:
    """Draw obstacles as shaded surfaces on 3-D axes (a new figure when ``ax`` is None).

    Args:
        obstacles: a :class:`~tdcr.Sphere`, :class:`~tdcr.Capsule` or :class:`~tdcr.Box`, or
            a sequence of them (positions and sizes in m).
        ax: 3-D axes to draw on.
        color: one matplotlib colour, or one per obstacle.
        alpha: opacity of the surfaces, 0…1.
        resolution: facets around a sphere or capsule.
        edgecolor: facet edge colour.
        equal: grow the cubic, equal-aspect limits to contain the obstacles.

    Returns:
        :class:`ObstacleArtists`, one ``Poly3DCollection`` per obstacle.
    """
    if isinstance(obstacles, (Sphere, Capsule, Box)):
        obstacles = (obstacles,)
    obstacles = tuple(obstacles)
    ax = _new_axes3d(ax)
    cols = _segment_colors(len(obstacles), color)
    surfaces = []
    for obs, rgba in zip(obstacles, cols):
        quads, normals, bounds = _obstacle_mesh(obs, resolution)
        coll = Poly3DCollection(quads, facecolors=_shade(normals, rgba, alpha), edgecolors=edgecolor, linewidths=0.2)
        coll.set_label(type(obs).__name__.lower())
        ax.add_collection3d(coll)
        surfaces.append(coll)
        _grow_bounds(ax, bounds)
    if equal:
        set_axes_equal(ax)
    return ObstacleArtists(ax=ax, surfaces=tuple(surfaces), obstacles=obstacles)


# --------------------------------------------------------------------------------------------
# Robot
# --------------------------------------------------------------------------------------------


def plot_robot(
    robot: Robot,
    q: Any,
    ax: Optional[Axes3D] = None,
    *,
    tube: bool = True,
    disks: bool = True,
    tendons: bool = True,
    frames: bool = True,
    obstacles: Union[Obstacle, Sequence[Obstacle]] = (),
    colors: Optional[Sequence[ColorLike]] = None,
    alpha: float = 1.0,
    tube_alpha: Optional[float] = None,
    points_per_segment: int = 16,
    n_around: int = 16,
    disks_per_segment: Optional[int] = None,
    disk_model: str = "arc",
    frame_length: Optional[float] = None,
    linewidth: float = 3.0,
    equal: bool = True,
    label: Optional[str] = None,
) -> RobotArtists:
    """Draw a robot at configuration ``q`` on 3-D axes (a new figure when ``ax`` is None).

    Args:
        robot: the :class:`~tdcr.Robot`.
        q: configuration (2m,) [κ1, φ1, κ2, φ2, …] in 1/m and rad.
        ax: 3-D axes to draw on.
        tube: draw each segment's backbone as a tube of its outer ``radius`` (m); segments
            without a radius, or ``tube=False``, get a line of width ``linewidth`` (pt).
        disks: draw the spacer disks (radius: the segment's ``radius``, else 1.3 R); a
            segment without ``disks`` shows ``disks_per_segment`` (default 5) for reference.
        disk_model: where the disks and tendon holes sit. "arc" (default): on the
            constant-curvature backbone, ``frame_at(q, s)`` at the disk arc lengths;
            "chain": the discrete disk chain of :meth:`tdcr.Robot.disk_frames` (half-link,
            bend, half-link; ERRATA E7, the MuJoCo model), whose straight tendon chords have
            exactly the lengths of ``tendon_lengths`` for a robot with disks. The two differ
            by O(ds²), well under a millimetre for ten disks per 0.2 m segment.
        tendons: draw every tendon through its holes, from the base disk to the end disk of
            its segment.
        frames: draw the segment-end frames Σ0 … Σm as triads (x red, y green, z blue) of
            length ``frame_length`` (m; default 0.3 × the shortest segment).
        obstacles: obstacles to draw as well (see :func:`plot_obstacles`).
        colors: one colour per segment (cycled), or one colour for all; default tab10.
        alpha: overall opacity 0…1 (snapshots use less).
        tube_alpha: opacity of the tube; default 0.35·alpha when disks or tendons are drawn
            (they run inside the outer radius), else alpha.
        points_per_segment: tube/line samples along each segment.
        n_around: tube facets around the backbone.
        equal: grow the cubic, equal-aspect limits to contain the robot.
        label: legend label of the first segment's artist.

    Returns:
        :class:`RobotArtists` (artists by part; ``update(q)`` moves them).
    """
    q = _check_q(robot, q).copy()
    q.setflags(write=False)
    ax = _new_axes3d(ax)
    if isinstance(obstacles, (Sphere, Capsule, Box)):
        obstacles = (obstacles,)
    obs_art = plot_obstacles(obstacles, ax, equal=False) if len(obstacles) else None
    geo_obj = _RobotGeometry(
        robot,
        points_per_segment=points_per_segment,
        n_around=n_around,
        disks_per_segment=disks_per_segment,
        frame_length=frame_length,
        disk_model=disk_model,
    )
    geo = geo_obj.compute(q)
    m = robot.n_segments
    cols = _segment_colors(m, colors)
    if tube_alpha is None:
        tube_alpha = alpha * (0.35 if (disks or tendons) else 1.0)
    backbone: List[Any] = []
    for i in range(m):
        lab = label if i == 0 else None
        if tube and geo["tube"][i] is not None:
            coll = Poly3DCollection(
                geo["tube"][i],
                facecolors=_shade(geo["tube_normals"][i], cols[i], tube_alpha),
                edgecolors="none",
                linewidths=0.0,
            )
            if lab:
                coll.set_label(lab)
            ax.add_collection3d(coll)
            backbone.append(coll)
        else:
            c = geo["centerline"][i]
            (line,) = ax.plot(
                c[:, 0], c[:, 1], c[:, 2], color=cols[i], lw=linewidth, alpha=alpha, solid_capstyle="round", label=lab
            )
            backbone.append(line)
    disk_art: List[Poly3DCollection] = []
    if disks:
        for i in range(m):
            face = cols[i].copy()
            face[:3] = 0.75 * face[:3] + 0.25
            face[3] = 0.45 * alpha
            edge = cols[i].copy()
            edge[:3] *= 0.6
            edge[3] = alpha
            fcs = np.repeat(face[None], len(geo["disks"][i]), 0)
            if i == 0:
                fcs[0] = (0.5, 0.5, 0.5, 0.9 * alpha)  # base disk
            coll = Poly3DCollection(geo["disks"][i], facecolors=fcs, edgecolors=edge, linewidths=0.5)
            ax.add_collection3d(coll)
            disk_art.append(coll)
    tendon_art: List[Line3D] = []
    if tendons:
        for (seg, _), pts in zip(geo_obj.tendons, geo["tendons"]):
            c = cols[seg].copy()
            c[:3] *= 0.55
            (line,) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=c, lw=1.2, alpha=alpha)
            tendon_art.append(line)
    frame_art: List[Tuple[Line3D, Line3D, Line3D]] = []
    if frames:
        for k in range(m + 1):
            triad = []
            for a in range(3):
                seg = geo["frames"][k, a]
                (line,) = ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=_AXIS_COLORS[a], lw=1.5, alpha=alpha)
                triad.append(line)
            frame_art.append((triad[0], triad[1], triad[2]))
    _grow_bounds(ax, _geometry_points(geo))
    if equal:
        set_axes_equal(ax)
    return RobotArtists(
        ax=ax,
        robot=robot,
        q=q,
        backbone=tuple(backbone),
        disks=tuple(disk_art),
        tendons=tuple(tendon_art),
        frames=tuple(frame_art),
        obstacles=obs_art,
        _geometry=geo_obj,
        _style={"colors": cols, "tube_alpha": tube_alpha},
    )


# --------------------------------------------------------------------------------------------
# Plans
# --------------------------------------------------------------------------------------------


def _plan_indices(plan: Any, times: Optional[Sequence[float]], n_snapshots: int) -> np.ndarray:
    t = np.asarray(plan.t, dtype=float)
    if len(t) == 0:
        raise ValueError("plan: has no steps")
    if times is None:
        n = max(1, min(int(n_snapshots), len(t)))
        return np.unique(np.round(np.linspace(0, len(t) - 1, n)).astype(int))
    wanted = np.atleast_1d(np.asarray(times, dtype=float))
    if np.any(wanted < t[0] - 1e-9) or np.any(wanted > t[-1] + 1e-9):
        raise ValueError(f"times: must lie in the plan's [{t[0]:g}, {t[-1]:g}] s")
    return np.array([int(np.argmin(np.abs(t - x))) for x in wanted])


def _is_axes(x: Any) -> bool:
    return hasattr(x, "get_figure") and hasattr(x, "plot")


def _old_plan_order(args: tuple) -> bool:
    """plot_plan(plan, times, ax), the old order: the second argument is not an axes (nor
    None), or the third is one."""
    return (args[1] is not None and not _is_axes(args[1])) or (len(args) > 2 and _is_axes(args[2]))


@legacy_positional(("times", "ax"), start=1, when=_old_plan_order)
@legacy_positional(("times",))
def plot_plan(
    plan: Any,
    ax: Optional[Axes3D] = None,
    *,
    times: Optional[Sequence[float]] = None,
    n_snapshots: int = 5,
    tube: bool = True,
    disks: bool = False,
    tendons: bool = False,
    frames: bool = False,
    show_points: bool = True,
    min_alpha: float = 0.25,
    **robot_kwargs: Any,
) -> PlanArtists:
    """Draw snapshots of a plan's arm, its tip path, the target path and the obstacles.

    As in every ``plot_*`` function, ``ax`` comes right after what is drawn
    (``plot_robot(robot, q, ax)``, ``plot_plan(plan, ax)``, ``plot_comparison(report, ax)``);
    pass the rest by keyword (``plot_plan(plan, ax, times=[0, 5])``). The older calls
    ``plot_plan(plan, ax, times)`` and ``plot_plan(plan, times, ax)`` still work (the latter
    recognised by which argument is the axes) and warn.

    Args:
        plan: a :class:`tdcr.Plan` from :func:`tdcr.plan_dcm` (or ``Scenario.run()``).
        ax: 3-D axes to draw on (a new figure when None).
        times: snapshot times in s (nearest steps are drawn); default ``n_snapshots`` steps
            evenly spaced from the first to the last.
        tube: draw each snapshot's backbone tube, as in :func:`plot_robot`.
        disks: draw each snapshot's spacer disks.
        tendons: draw each snapshot's tendons.
        frames: draw each snapshot's frame triads.
        show_points: also draw the paths of the characteristic points ``plan.points``.
        min_alpha: opacity of the first snapshot; later ones fade in to 1.
        robot_kwargs: further :func:`plot_robot` arguments (``colors``, …).

    Returns:
        :class:`PlanArtists`.
    """
    ax = _new_axes3d(ax)
    obs = tuple(getattr(plan, "obstacles", ()) or ())
    obs_art = plot_obstacles(obs, ax, equal=False) if obs else None
    idx = _plan_indices(plan, times, n_snapshots)
    q_all = _plan_q(plan)
    alphas = np.linspace(min_alpha, 1.0, len(idx)) if len(idx) > 1 else np.ones(1)
    snaps = []
    for a, k in zip(alphas, idx):
        snaps.append(
            plot_robot(
                plan.robot,
                q_all[k],
                ax,
                tube=tube,
                disks=disks,
                tendons=tendons,
                frames=frames,
                alpha=float(a),
                equal=False,
                **robot_kwargs,
            )
        )
    tip = _plan_tip(plan)
    (tip_line,) = ax.plot(tip[:, 0], tip[:, 1], tip[:, 2], color="k", lw=1.6, label="tip path")
    target_line = None
    target = getattr(plan, "target", None)
    if target is not None:
        target = np.asarray(target, dtype=float)
        (target_line,) = ax.plot(
            target[:, 0], target[:, 1], target[:, 2], color="tab:orange", lw=1.6, ls="--", label="target"
        )
        _grow_bounds(ax, target)
    point_lines = []
    if show_points and len(getattr(plan, "points", ())):
        fr = np.asarray(plan.robot.forward(q_all))
        for k in plan.points:
            p = fr[:, int(k), :3, 3]
            (ln,) = ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:purple", lw=1.0, ls=":", label=f"P (Σ{int(k)})")
            point_lines.append(ln)
            _grow_bounds(ax, p)
    _grow_bounds(ax, tip)
    set_axes_equal(ax)
    ax.legend(loc="upper left", fontsize="small")
    t = np.asarray(plan.t, dtype=float)
    return PlanArtists(
        ax=ax,
        snapshots=tuple(snaps),
        tip_path=tip_line,
        target=target_line,
        points=tuple(point_lines),
        obstacles=obs_art,
        indices=idx,
        times=t[idx],
    )


def metrics_panels(plan: Any) -> Tuple[str, ...]:
    """The panels :func:`plot_metrics` draws for ``plan``, top to bottom.

    "tip_error" always; "clearance" when the plan has obstacles (a finite clearance somewhere);
    "alphas" when it has characteristic points. A plan without obstacles or points (the
    paper's Fig 4) gets one panel, not two empty ones.
    """
    panels = ["tip_error"]
    if np.any(np.isfinite(np.asarray(plan.clearance, dtype=float))):
        panels.append("clearance")
    if np.asarray(plan.alphas, dtype=float).reshape(len(plan.t), -1).shape[1]:
        panels.append("alphas")
    return tuple(panels)


def plot_metrics(
    plan: Any, axes: Optional[Sequence[Axes]] = None, *, figure: Optional[Union[Figure, SubFigure]] = None
) -> MetricsArtists:
    """Plot a plan's tip error, clearance and DCM scale factors α against time.

    Panels (:func:`metrics_panels` says which the plan has): "tip_error", the tip position
    error in mm, with the orientation error in degrees on a twin axis when the plan has one (it
    is NaN for a position task); "clearance", the clearance to the obstacles in mm (0 is
    contact, negative is penetration), only with obstacles; "alphas", α_k of each
    characteristic point (0: inactive), only with characteristic points. What a plan does not
    have is said in the first panel's title. Time in s, on a shared axis.

    Args:
        plan: a :class:`tdcr.Plan`.
        axes: 2-D axes to draw on, one per panel of ``metrics_panels(plan)``.
        figure: a figure or subfigure to add the panels to (one column), when ``axes`` is None.
            With neither, a new figure.

    Returns:
        :class:`MetricsArtists`.

    Raises:
        ValueError: ``axes`` does not hold one axes per panel, or both ``axes`` and
            ``figure`` were given.
    """
    panels = metrics_panels(plan)
    if axes is None:
        if figure is None:
            figure = plt.figure(figsize=(6.0, 1.0 + 1.8 * len(panels)), layout="constrained")
        axs = figure.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
        axes = list(axs)
    elif figure is not None:
        raise ValueError("figure: give either axes or figure, not both")
    axes = list(axes)
    if len(axes) != len(panels):
        raise ValueError(
            f"axes: expected {len(panels)} axes, one per panel {panels} (see tdcr.plot.metrics_panels), got {len(axes)}"
        )
    fig = axes[0].figure
    ax_of = dict(zip(panels, axes))
    t = np.asarray(plan.t, dtype=float)
    lines: Dict[str, Tuple[Any, ...]] = {"clearance": (), "alphas": ()}
    missing = []
    ax = ax_of["tip_error"]
    ep = 1e3 * np.asarray(plan.tip_position_error, dtype=float)
    lines["tip_position_error"] = tuple(ax.plot(t, ep, color="tab:blue", label="position"))
    ax.set_ylabel("tip position error [mm]", color="tab:blue")
    eo = np.degrees(np.asarray(plan.tip_orientation_error, dtype=float))
    twin = None
    if np.any(np.isfinite(eo)):  # NaN throughout: a position task, orientation free
        twin = ax.twinx()
        lines["tip_orientation_error"] = tuple(twin.plot(t, eo, color="tab:orange", ls="--", label="orientation"))
        twin.set_ylabel("orientation error [deg]", color="tab:orange")
    else:
        lines["tip_orientation_error"] = ()
        missing.append("orientation free (position task)")
    if "clearance" in ax_of:
        ax = ax_of["clearance"]
        clear = np.asarray(plan.clearance, dtype=float)
        lines["clearance"] = tuple(ax.plot(t, 1e3 * clear, color="tab:green"))
        ax.axhline(0.0, color="tab:red", lw=0.8, ls=":")
        ax.set_ylabel("clearance [mm]")
        if bool(getattr(plan, "collided", False)):
            ax.set_title("collided", color="tab:red", fontsize="small")
    else:
        missing.append("no obstacles")
    if "alphas" in ax_of:
        ax = ax_of["alphas"]
        al = np.asarray(plan.alphas, dtype=float).reshape(len(t), -1)
        pts = tuple(getattr(plan, "points", ()))
        lines["alphas"] = tuple(
            ax.plot(t, al[:, k], label=f"α{k + 1}" + (f" (Σ{pts[k]})" if k < len(pts) else ""))[0]
            for k in range(al.shape[1])
        )
        ax.legend(fontsize="small")
        ax.set_ylabel("α [-]")
    else:
        missing.append("no characteristic points")
    if missing:
        ax_of["tip_error"].set_title(", ".join(missing), fontsize="small")
    axes[-1].set_xlabel("t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return MetricsArtists(figure=fig, axes=tuple(axes), panels=panels, orientation_axis=twin, lines=lines)
