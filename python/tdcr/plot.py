"""Matplotlib drawings of tendon-driven continuum robots and of DCM plans.

Everything here draws on 3-D axes with an equal aspect ratio and SI units on the axis labels
(metres), works on a headless backend (Agg) and never calls ``plt.show()``: each function
returns the matplotlib objects it made, in a small frozen result.

- :func:`plot_robot`: backbone tube (or line), spacer disks, tendons through their holes and
  the segment-end frames Σ0 … Σm.
- :func:`plot_obstacles`: :class:`~tdcr.Sphere`, :class:`~tdcr.Capsule` and
  :class:`~tdcr.Box` as shaded surfaces.
- :func:`plot_plan`: snapshots of a plan (:func:`tdcr.plan_dcm`), its tip path and target.
- :func:`plot_metrics`: tip error, clearance and the DCM scale factors α over time.
- :func:`animate_plan`: a GIF (pillow) or MP4 (ffmpeg) of a plan, frames subsampled.
- :func:`interactive`: sliders per κ and φ, or per tendon length, in Jupyter
  (needs ``pip install 'tdcr[interactive]'``).

Geometry. The disks, holes and tube are placed with the physical (parallel-transported,
torsion-free) disk frames, ``frame_at(q, s)`` at the disk arc lengths. For a robot in the
paper's convention those are the torsion-free frames of the cumulative angles
ψ_i = φ_1 + … + φ_i (ERRATA E17), so the drawing shows the real disks while the triads show
the robot's own (rolled) frames Σ_k. Tendon j of segment i runs through the hole
(R_i cos β_ij, R_i sin β_ij, 0) of every disk from the base disk to the end disk of segment i:
in straight chords between disks when the segment has ``disks``, along the arc otherwise.
``disk_model="chain"`` places the disks by the discrete disk chain of ERRATA E7 instead
(:meth:`tdcr.Robot.disk_frames`), whose chords have exactly the modelled tendon lengths.
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

try:
    import matplotlib.pyplot as plt
    from matplotlib import colors as mcolors
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)
    from mpl_toolkits.mplot3d.art3d import Line3D, Poly3DCollection
except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
    raise ImportError(
        "tdcr.plot needs matplotlib (and pillow for GIFs): pip install 'tdcr[plot]'"
    ) from exc

from ._robot import Robot
from .obstacles import Box, Capsule, Sphere

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

__all__ = [
    "RobotArtists",
    "ObstacleArtists",
    "PlanArtists",
    "MetricsArtists",
    "AnimationResult",
    "InteractiveView",
    "plot_robot",
    "plot_obstacles",
    "plot_plan",
    "plot_metrics",
    "animate_plan",
    "interactive",
    "set_axes_equal",
]

Obstacle = Union[Sphere, Capsule, Box]
ColorLike = Any

_LIGHT = np.array([-0.45, -0.55, 0.70]) / np.linalg.norm([-0.45, -0.55, 0.70])
_AXIS_COLORS = ("tab:red", "tab:green", "tab:blue")
_DEFAULT_DISKS = 5


# --------------------------------------------------------------------------------------------
# Axes helpers
# --------------------------------------------------------------------------------------------

def _new_axes3d(ax: Optional[Axes], figsize: Tuple[float, float] = (6.0, 6.0)) -> Axes:
    if ax is None:
        fig = plt.figure(figsize=figsize)
        ax = fig.add_subplot(projection="3d")
    elif getattr(ax, "name", None) != "3d":
        raise ValueError("ax: expected 3-D axes, e.g. fig.add_subplot(projection='3d')")
    return ax


def _grow_bounds(ax: Axes, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Union of what tdcr drew on ``ax`` so far and ``points`` (N, 3), stored on the axes."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    old = getattr(ax, "_tdcr_bounds", None)
    if pts.size:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if old is not None:
            lo, hi = np.minimum(lo, old[0]), np.maximum(hi, old[1])
    elif old is not None:
        lo, hi = old
    else:  # nothing drawn yet: a 0.2 m cube about the origin, not remembered
        return np.full(3, -0.1), np.full(3, 0.1)
    ax._tdcr_bounds = (lo, hi)  # type: ignore[attr-defined]
    return lo, hi


def set_axes_equal(ax: Axes, lo: Optional[Sequence[float]] = None,
                   hi: Optional[Sequence[float]] = None, *, pad: float = 0.05) -> Axes:
    """Give 3-D axes a cube of limits around ``lo``…``hi`` (m) and an equal box aspect.

    Without ``lo``/``hi`` the box is everything tdcr has drawn on ``ax``. ``pad`` is a
    fraction of the largest extent added on every side. Labels read "x [m]", "y [m]", "z [m]".
    Returns ``ax``.
    """
    if lo is None or hi is None:
        lo, hi = _grow_bounds(ax, np.empty((0, 3)))
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    center = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo))
    half = max(half, 1e-3) * (1.0 + 2.0 * pad)
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    return ax


def _segment_colors(n: int, colors: Optional[Sequence[ColorLike]] = None) -> List[np.ndarray]:
    if colors is None:
        if n <= 10:
            palette = [plt.get_cmap("tab10")(i) for i in range(n)]
        else:
            palette = [plt.get_cmap("viridis")(x) for x in np.linspace(0.0, 0.9, n)]
    elif mcolors.is_color_like(colors):
        palette = [colors] * n
    else:
        colors = list(colors)
        palette = [colors[i % len(colors)] for i in range(n)]
    return [np.array(mcolors.to_rgba(c)) for c in palette]


def _shade(normals: np.ndarray, rgba: np.ndarray, alpha: float) -> np.ndarray:
    """Face colours (N, 4) of a Lambert-shaded surface with unit ``normals`` (N, 3)."""
    lam = np.clip(normals @ _LIGHT, -1.0, 1.0)
    k = 0.45 + 0.55 * (0.5 + 0.5 * lam)
    out = np.empty((len(normals), 4))
    out[:, :3] = np.clip(rgba[:3] * k[:, None], 0.0, 1.0)
    out[:, 3] = alpha
    return out


def _grid_quads(grid: np.ndarray) -> np.ndarray:
    """Quads (N, 4, 3) of a (rows, cols, 3) vertex grid."""
    a, b = grid[:-1, :-1], grid[1:, :-1]
    c, d = grid[1:, 1:], grid[:-1, 1:]
    return np.stack([a, b, c, d], axis=2).reshape(-1, 4, 3)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


# --------------------------------------------------------------------------------------------
# Robot geometry
# --------------------------------------------------------------------------------------------

def _physical(robot: Robot, q: np.ndarray) -> Tuple[Robot, np.ndarray]:
    """The torsion-free twin of ``robot`` and its configuration: the physical disk frames."""
    if robot.convention == "torsion_free":
        return robot, q
    twin = Robot(list(robot.segments))
    qt = np.array(q, dtype=float)
    qt[1::2] = np.cumsum(q[1::2])
    return twin, qt


def _check_q(robot: Robot, q: Any) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.n_config,):
        raise ValueError(f"q: expected shape ({robot.n_config},) [κ1, φ1, …] in 1/m and rad, "
                         f"got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("q: must be finite")
    return arr


class _RobotGeometry:
    """Sample points of a robot drawing, recomputed for each configuration."""

    def __init__(self, robot: Robot, *, points_per_segment: int, n_around: int,
                 disks_per_segment: Optional[int], frame_length: Optional[float],
                 disk_model: str = "arc") -> None:
        if disk_model not in ("arc", "chain"):
            raise ValueError(f"disk_model: expected 'arc' or 'chain', got {disk_model!r}")
        self.robot = robot
        segs = list(robot.segments)
        self.lengths = np.array([s.length for s in segs])
        self.starts = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.total = float(np.sum(self.lengths))
        self.radii = [s.radius for s in segs]
        self.disk_radii = [s.radius if s.radius is not None else 1.3 * s.tendon_radius
                           for s in segs]
        self.n_disks = [int(s.disks) if s.disks else int(disks_per_segment or _DEFAULT_DISKS)
                        for s in segs]
        self.chords = [bool(s.disks) for s in segs]
        self.chain = disk_model == "chain"
        if self.chain:
            if not all(self.chords):  # one count for all: disk_frames takes a single n
                n = int(disks_per_segment or _DEFAULT_DISKS)
                self.n_disks = [n] * len(segs)
            self.chords = [True] * len(segs)
        pps = max(int(points_per_segment), 2)
        self.tube_s = [s0 + ell * np.linspace(0.0, 1.0, pps + 1)
                       for s0, ell in zip(self.starts, self.lengths)]
        self.disk_s = [s0 + ell * np.arange(1, n + 1) / n
                       for s0, ell, n in zip(self.starts, self.lengths, self.n_disks)]
        theta = np.linspace(0.0, 2.0 * np.pi, max(int(n_around), 3) + 1)
        self.ring = np.stack([np.cos(theta), np.sin(theta)], axis=1)  # (n_around+1, 2)
        self.disk_ring = np.stack([np.cos(theta[:-1]), np.sin(theta[:-1])], axis=1)
        # Tendons: (segment it ends in, hole offset (2,) in disk frames).
        self.tendons: List[Tuple[int, np.ndarray]] = []
        for i, s in enumerate(segs):
            for beta in s.tendon_angles:
                self.tendons.append((i, s.tendon_radius * np.array([math.cos(beta),
                                                                    math.sin(beta)])))
        # Arc lengths a tendon passes within segment k (chords between disks, or the arc).
        self.route_s = [np.concatenate([[s0], ds]) if chord else ts
                        for s0, ds, chord, ts in zip(self.starts, self.disk_s, self.chords,
                                                     self.tube_s)]
        self.frame_length = float(frame_length) if frame_length is not None else \
            0.3 * float(np.min(self.lengths))

    def frames(self, robot: Robot, q: np.ndarray, s: np.ndarray) -> np.ndarray:
        s = np.clip(s, 0.0, robot.total_length)
        return np.stack([robot.frame_at(q, float(x)) for x in s])

    def compute(self, q: np.ndarray) -> Dict[str, Any]:
        phys, qp = _physical(self.robot, q)
        tube_f = [self.frames(phys, qp, s) for s in self.tube_s]
        if self.chain:  # the discrete disk chain of ERRATA E7 (the MuJoCo model)
            declared = [s.disks for s in phys.segments]
            chain = phys.disk_frames(qp) if declared == self.n_disks else \
                phys.disk_frames(qp, self.n_disks[0])
            ends = np.cumsum([0] + self.n_disks)
            base = chain[:1]
            disk_f = [chain[1 + a:1 + b] for a, b in zip(ends[:-1], ends[1:])]
            route_f = [np.concatenate([chain[a:a + 1], f]) for a, f in zip(ends[:-1], disk_f)]
        else:
            route_f = [tf if not chord else self.frames(phys, qp, s)
                       for tf, chord, s in zip(tube_f, self.chords, self.route_s)]
            base = phys.frame_at(qp, 0.0)[None]
            disk_f = [self.frames(phys, qp, s) for s in self.disk_s]
        out: Dict[str, Any] = {"centerline": [f[:, :3, 3] for f in tube_f]}
        tubes, normals = [], []
        for f, r in zip(tube_f, self.radii):
            if r is None:
                tubes.append(None)
                normals.append(None)
                continue
            radial = (self.ring[None, :, 0, None] * f[:, None, :3, 0]
                      + self.ring[None, :, 1, None] * f[:, None, :3, 1])  # (n_s, n_ar, 3)
            grid = f[:, None, :3, 3] + r * radial
            tubes.append(_grid_quads(grid))
            normals.append(_unit(_grid_quads(radial).mean(axis=1)))
        out["tube"], out["tube_normals"] = tubes, normals
        disks = []
        all_disk_f = [np.concatenate([base, disk_f[0]])] + disk_f[1:]
        for f, r in zip(all_disk_f, self.disk_radii):
            ring = (self.disk_ring[None, :, 0, None] * f[:, None, :3, 0]
                    + self.disk_ring[None, :, 1, None] * f[:, None, :3, 1])
            disks.append(f[:, None, :3, 3] + r * ring)  # (n_disks, n_ring, 3)
        out["disks"] = disks
        tendons = []
        for seg, hole in self.tendons:
            pts = []
            for k in range(seg + 1):
                f = route_f[k] if k == 0 else route_f[k][1:]
                pts.append(f[:, :3, 3] + hole[0] * f[:, :3, 0] + hole[1] * f[:, :3, 1])
            tendons.append(np.concatenate(pts))
        out["tendons"] = tendons
        sig = self.robot.forward(q)
        o = sig[:, :3, 3]
        axes = np.stack([np.stack([o, o + self.frame_length * sig[:, :3, a]], axis=1)
                         for a in range(3)], axis=1)  # (m+1, 3, 2, 3)
        out["frames"] = axes
        return out


def _geometry_points(geo: Dict[str, Any]) -> np.ndarray:
    pts = [c for c in geo["centerline"]]
    pts += [t.reshape(-1, 3) for t in geo["tube"] if t is not None]
    pts += [d.reshape(-1, 3) for d in geo["disks"]]
    pts.append(geo["frames"].reshape(-1, 3))
    return np.concatenate(pts)


# --------------------------------------------------------------------------------------------
# Result types
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ObstacleArtists:
    """What :func:`plot_obstacles` drew: one ``Poly3DCollection`` per obstacle."""

    ax: Axes
    surfaces: Tuple[Poly3DCollection, ...]
    obstacles: Tuple[Obstacle, ...]

    @property
    def figure(self) -> Figure:
        """The figure of ``ax``."""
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

    ax: Axes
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
    def figure(self) -> Figure:
        """The figure of ``ax``."""
        return self.ax.figure

    @property
    def artists(self) -> Tuple[Any, ...]:
        """Every matplotlib artist drawn (robot parts, then obstacles)."""
        obs = self.obstacles.artists if self.obstacles is not None else ()
        return tuple(self.backbone) + tuple(self.disks) + tuple(self.tendons) + \
            tuple(line for triad in self.frames for line in triad) + tuple(obs)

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

    ax: Axes
    snapshots: Tuple[RobotArtists, ...]
    tip_path: Line3D
    target: Optional[Line3D]
    points: Tuple[Line3D, ...]
    obstacles: Optional[ObstacleArtists]
    indices: np.ndarray
    times: np.ndarray

    @property
    def figure(self) -> Figure:
        """The figure of ``ax``."""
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
    """What :func:`plot_metrics` drew: the axes (tip error, clearance, α), the twin axis of
    the orientation error (None for a position task), and the lines by name:
    "tip_position_error", "tip_orientation_error", "clearance", "alphas" (empty tuples for
    what the plan does not have)."""

    figure: Figure
    axes: Tuple[Axes, ...]
    orientation_axis: Optional[Axes]
    lines: Dict[str, Tuple[Line2D, ...]]


@dataclass(frozen=True)
class AnimationResult:
    """What :func:`animate_plan` wrote: the file, the plan steps shown (``indices``), the
    frame rate (1/s), the figure (closed after writing unless ``close=False``), and the arm's
    artists and the tip trail, left at the last frame."""

    path: Path
    indices: np.ndarray
    fps: float
    figure: Figure
    robot: RobotArtists
    tip_trail: Line3D

    @property
    def n_frames(self) -> int:
        """Number of frames written."""
        return int(len(self.indices))


# --------------------------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------------------------

def _obstacle_mesh(obs: Obstacle, resolution: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quads (N, 4, 3), outward unit normals (N, 3) and bounding points of an obstacle."""
    n = max(int(resolution), 6)
    if isinstance(obs, Sphere):
        u = np.linspace(0.0, 2.0 * np.pi, n + 1)
        v = np.linspace(-0.5 * np.pi, 0.5 * np.pi, n // 2 + 1)
        d = np.stack([np.cos(v)[:, None] * np.cos(u)[None], np.cos(v)[:, None] * np.sin(u)[None],
                      np.sin(v)[:, None] * np.ones_like(u)[None]], axis=-1)
        quads = _grid_quads(obs.center + obs.radius * d)
        normals = _unit(quads.mean(axis=1) - obs.center)
        bounds = np.array([obs.center - obs.radius, obs.center + obs.radius])
        return quads, normals, bounds
    if isinstance(obs, Capsule):
        a, b, r = np.asarray(obs.a), np.asarray(obs.b), obs.radius
        axis = b - a
        length = float(np.linalg.norm(axis))
        e3 = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
        helper = np.array([1.0, 0.0, 0.0]) if abs(e3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        e1 = _unit(np.cross(e3, helper))
        e2 = np.cross(e3, e1)
        u = np.linspace(0.0, 2.0 * np.pi, n + 1)
        half = n // 4 + 1
        lat = np.concatenate([np.linspace(-0.5 * np.pi, 0.0, half),
                              np.linspace(0.0, 0.5 * np.pi, half)])
        centers = np.concatenate([np.repeat(a[None], half, 0), np.repeat(b[None], half, 0)])
        d = (np.cos(lat)[:, None, None] * (np.cos(u)[None, :, None] * e1 + np.sin(u)[None, :, None] * e2)
             + np.sin(lat)[:, None, None] * e3)
        quads = _grid_quads(centers[:, None] + r * d)
        normals = _unit(_grid_quads(d).mean(axis=1))
        bounds = np.array([np.minimum(a, b) - r, np.maximum(a, b) + r])
        return quads, normals, bounds
    if isinstance(obs, Box):
        R = np.asarray(obs.rotation)
        h = np.asarray(obs.half_extents)
        c = np.asarray(obs.center)
        quads, normals = [], []
        for ax_i in range(3):
            j, k = [x for x in range(3) if x != ax_i]
            for sign in (-1.0, 1.0):
                local = []
                for sj, sk in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    p = np.zeros(3)
                    p[ax_i], p[j], p[k] = sign * h[ax_i], sj * h[j], sk * h[k]
                    local.append(p)
                quads.append(c + np.array(local) @ R.T)
                normals.append(sign * R[:, ax_i])
        quads_a = np.array(quads)
        return quads_a, np.array(normals), quads_a.reshape(-1, 3)
    raise TypeError(f"obstacle: expected tdcr.Sphere, Capsule or Box, got {type(obs).__name__}")


def plot_obstacles(obstacles: Union[Obstacle, Sequence[Obstacle]], ax: Optional[Axes] = None,
                   *, color: ColorLike = "0.6", alpha: float = 0.45, resolution: int = 24,
                   edgecolor: ColorLike = "none", equal: bool = True) -> ObstacleArtists:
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
        coll = Poly3DCollection(quads, facecolors=_shade(normals, rgba, alpha),
                                edgecolors=edgecolor, linewidths=0.2)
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

def plot_robot(robot: Robot, q: Any, ax: Optional[Axes] = None, *, tube: bool = True,
               disks: bool = True, tendons: bool = True, frames: bool = True,
               obstacles: Union[Obstacle, Sequence[Obstacle]] = (),
               colors: Optional[Sequence[ColorLike]] = None,
               alpha: float = 1.0, tube_alpha: Optional[float] = None,
               points_per_segment: int = 16, n_around: int = 16,
               disks_per_segment: Optional[int] = None, disk_model: str = "arc",
               frame_length: Optional[float] = None,
               linewidth: float = 3.0, equal: bool = True, label: Optional[str] = None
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
    geo_obj = _RobotGeometry(robot, points_per_segment=points_per_segment, n_around=n_around,
                             disks_per_segment=disks_per_segment, frame_length=frame_length,
                             disk_model=disk_model)
    geo = geo_obj.compute(q)
    m = robot.n_segments
    cols = _segment_colors(m, colors)
    if tube_alpha is None:
        tube_alpha = alpha * (0.35 if (disks or tendons) else 1.0)
    backbone: List[Any] = []
    for i in range(m):
        lab = label if i == 0 else None
        if tube and geo["tube"][i] is not None:
            coll = Poly3DCollection(geo["tube"][i],
                                    facecolors=_shade(geo["tube_normals"][i], cols[i], tube_alpha),
                                    edgecolors="none", linewidths=0.0)
            if lab:
                coll.set_label(lab)
            ax.add_collection3d(coll)
            backbone.append(coll)
        else:
            c = geo["centerline"][i]
            (line,) = ax.plot(c[:, 0], c[:, 1], c[:, 2], color=cols[i], lw=linewidth,
                              alpha=alpha, solid_capstyle="round", label=lab)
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
            coll = Poly3DCollection(geo["disks"][i], facecolors=fcs, edgecolors=edge,
                                    linewidths=0.5)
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
                (line,) = ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=_AXIS_COLORS[a],
                                  lw=1.5, alpha=alpha)
                triad.append(line)
            frame_art.append((triad[0], triad[1], triad[2]))
    _grow_bounds(ax, _geometry_points(geo))
    if equal:
        set_axes_equal(ax)
    return RobotArtists(ax=ax, robot=robot, q=q, backbone=tuple(backbone),
                        disks=tuple(disk_art), tendons=tuple(tendon_art),
                        frames=tuple(frame_art), obstacles=obs_art, _geometry=geo_obj,
                        _style={"colors": cols, "tube_alpha": tube_alpha})


# --------------------------------------------------------------------------------------------
# Plans
# --------------------------------------------------------------------------------------------

def _plan_q(plan: Any) -> np.ndarray:
    """The plan's configurations (T, 2m) as [κ1, φ1, …], whatever coordinates it stores."""
    q = np.asarray(plan.q, dtype=float)
    if getattr(plan, "coordinates", "kappa_phi") == "curvature":
        from ._core import to_kappa_phi

        q = np.asarray(to_kappa_phi(q), dtype=float)
    return q


def _plan_tip(plan: Any) -> np.ndarray:
    frames = np.asarray(plan.robot.forward(_plan_q(plan)))
    return frames[:, -1, :3, 3]


def _plan_indices(plan: Any, times: Optional[Sequence[float]], n_snapshots: int) -> np.ndarray:
    t = np.asarray(plan.t, dtype=float)
    if len(t) == 0:
        raise ValueError("plan: has no steps")
    if times is None:
        n = max(1, min(int(n_snapshots), len(t)))
        return np.unique(np.round(np.linspace(0, len(t) - 1, n)).astype(int))
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if np.any(times < t[0] - 1e-9) or np.any(times > t[-1] + 1e-9):
        raise ValueError(f"times: must lie in the plan's [{t[0]:g}, {t[-1]:g}] s")
    return np.array([int(np.argmin(np.abs(t - x))) for x in times])


def plot_plan(plan: Any, times: Optional[Sequence[float]] = None, ax: Optional[Axes] = None,
              *, n_snapshots: int = 5, tube: bool = True, disks: bool = False,
              tendons: bool = False, frames: bool = False, show_points: bool = True,
              min_alpha: float = 0.25, **robot_kwargs: Any) -> PlanArtists:
    """Draw snapshots of a plan's arm, its tip path, the target path and the obstacles.

    Args:
        plan: a :class:`tdcr.Plan` from :func:`tdcr.plan_dcm` (or ``Scenario.run()``).
        times: snapshot times in s (nearest steps are drawn); default ``n_snapshots`` steps
            evenly spaced from the first to the last.
        ax: 3-D axes to draw on (a new figure when None).
        tube, disks, tendons, frames: parts of each snapshot, as in :func:`plot_robot`.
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
        snaps.append(plot_robot(plan.robot, q_all[k], ax, tube=tube, disks=disks,
                                tendons=tendons, frames=frames, alpha=float(a), equal=False,
                                **robot_kwargs))
    tip = _plan_tip(plan)
    (tip_line,) = ax.plot(tip[:, 0], tip[:, 1], tip[:, 2], color="k", lw=1.6, label="tip path")
    target_line = None
    target = getattr(plan, "target", None)
    if target is not None:
        target = np.asarray(target, dtype=float)
        (target_line,) = ax.plot(target[:, 0], target[:, 1], target[:, 2], color="tab:orange",
                                 lw=1.6, ls="--", label="target")
        _grow_bounds(ax, target)
    point_lines = []
    if show_points and len(getattr(plan, "points", ())):
        fr = np.asarray(plan.robot.forward(q_all))
        for k in plan.points:
            p = fr[:, int(k), :3, 3]
            (ln,) = ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:purple", lw=1.0, ls=":",
                            label=f"P (Σ{int(k)})")
            point_lines.append(ln)
            _grow_bounds(ax, p)
    _grow_bounds(ax, tip)
    set_axes_equal(ax)
    ax.legend(loc="upper left", fontsize="small")
    t = np.asarray(plan.t, dtype=float)
    return PlanArtists(ax=ax, snapshots=tuple(snaps), tip_path=tip_line, target=target_line,
                       points=tuple(point_lines), obstacles=obs_art, indices=idx, times=t[idx])


def plot_metrics(plan: Any, axes: Optional[Sequence[Axes]] = None) -> MetricsArtists:
    """Plot a plan's tip error, clearance and DCM scale factors α against time.

    Panels: (1) tip position error in mm, with the orientation error in degrees on a twin
    axis when the plan has one (it is NaN for a position task); (2) clearance to the obstacles
    in mm (0 is contact, negative is penetration); (3) α_k of each characteristic point
    (0: inactive). Time in s.

    Args:
        plan: a :class:`tdcr.Plan`.
        axes: three 2-D axes to draw on (a new 3-row figure when None).

    Returns:
        :class:`MetricsArtists`.
    """
    if axes is None:
        fig, axs = plt.subplots(3, 1, sharex=True, figsize=(6.0, 6.5), layout="constrained")
        axes = list(axs)
    axes = list(axes)
    if len(axes) != 3:
        raise ValueError(f"axes: expected 3 axes, got {len(axes)}")
    fig = axes[0].figure
    t = np.asarray(plan.t, dtype=float)
    lines: Dict[str, Tuple[Any, ...]] = {}
    ep = 1e3 * np.asarray(plan.tip_position_error, dtype=float)
    lines["tip_position_error"] = tuple(axes[0].plot(t, ep, color="tab:blue",
                                                     label="position"))
    axes[0].set_ylabel("tip position error [mm]", color="tab:blue")
    eo = np.degrees(np.asarray(plan.tip_orientation_error, dtype=float))
    twin = None
    if np.any(np.isfinite(eo)):  # NaN throughout: a position task, orientation free
        twin = axes[0].twinx()
        lines["tip_orientation_error"] = tuple(twin.plot(t, eo, color="tab:orange", ls="--",
                                                         label="orientation"))
        twin.set_ylabel("orientation error [deg]", color="tab:orange")
    else:
        lines["tip_orientation_error"] = ()
        axes[0].set_title("orientation free (position task)", fontsize="small")
    clear = np.asarray(plan.clearance, dtype=float)
    ax = axes[1]
    if np.any(np.isfinite(clear)):
        lines["clearance"] = tuple(ax.plot(t, 1e3 * clear, color="tab:green"))
        ax.axhline(0.0, color="tab:red", lw=0.8, ls=":")
    else:
        lines["clearance"] = ()
        ax.text(0.5, 0.5, "no obstacles", transform=ax.transAxes, ha="center", va="center")
    ax.set_ylabel("clearance [mm]")
    if bool(getattr(plan, "collided", False)):
        ax.set_title("collided", color="tab:red", fontsize="small")
    ax = axes[2]
    al = np.asarray(plan.alphas, dtype=float).reshape(len(t), -1)
    pts = tuple(getattr(plan, "points", ()))
    if al.shape[1]:
        lines["alphas"] = tuple(
            ax.plot(t, al[:, k], label=f"α{k + 1}" + (f" (Σ{pts[k]})" if k < len(pts) else ""))[0]
            for k in range(al.shape[1]))
        ax.legend(fontsize="small")
    else:
        lines["alphas"] = ()
        ax.text(0.5, 0.5, "no characteristic points", transform=ax.transAxes, ha="center",
                va="center")
    ax.set_ylabel("α [-]")
    ax.set_xlabel("t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return MetricsArtists(figure=fig, axes=tuple(axes), orientation_axis=twin, lines=lines)


def _frame_indices(n_steps: int, max_frames: int) -> np.ndarray:
    n = max(1, min(int(n_steps), int(max_frames)))
    return np.unique(np.round(np.linspace(0, n_steps - 1, n)).astype(int))


def animate_plan(plan: Any, path: Union[str, Path], *, fps: float = 15.0, max_frames: int = 60,
                 dpi: int = 80, figsize: Tuple[float, float] = (5.0, 5.0), tube: bool = True,
                 disks: bool = False, tendons: bool = False, frames: bool = False,
                 progress: bool = False, close: bool = True, **robot_kwargs: Any
                 ) -> AnimationResult:
    """Write an animation of a plan: a GIF (pillow) or, for a ``.mp4`` path, an MP4 (ffmpeg).

    The plan's steps are subsampled evenly to at most ``max_frames`` frames (first and last
    included), so a 1,000-step plan takes seconds. The arm, the target, the tip trail so far
    and the obstacles are drawn; the title shows the time in s.

    Args:
        plan: a :class:`tdcr.Plan`.
        path: output file, ``.gif`` or ``.mp4``; parent directories are created.
        fps: frames per second of the file.
        max_frames: the most frames to render.
        dpi, figsize: resolution (dots per inch) and size (inches) of the frames.
        tube, disks, tendons, frames: parts of the arm, as in :func:`plot_robot`.
        progress: show a tqdm progress bar while rendering (needs tqdm).
        close: close the figure after writing (it stays inspectable).
        robot_kwargs: further :func:`plot_robot` arguments.

    Returns:
        :class:`AnimationResult`.

    Raises:
        ValueError: another file suffix, or fps ≤ 0.
        RuntimeError: an MP4 was requested and ffmpeg is not on PATH.
    """
    from matplotlib.ticker import MaxNLocator

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path: expected a .gif or .mp4 file, got {path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError("animate_plan: writing MP4 needs ffmpeg on PATH; "
                           "install ffmpeg or write a .gif instead")
    if not fps > 0:
        raise ValueError(f"fps: must be positive, got {fps!r}")

    q_all = _plan_q(plan)
    t = np.asarray(plan.t, dtype=float)
    idx = _frame_indices(len(t), max_frames)
    tip = _plan_tip(plan)
    fig = plt.figure(figsize=figsize, dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    obs = tuple(getattr(plan, "obstacles", ()) or ())
    if obs:
        plot_obstacles(obs, ax, equal=False, resolution=18)
    target = getattr(plan, "target", None)
    if target is not None:
        target = np.asarray(target, dtype=float)
        ax.plot(target[:, 0], target[:, 1], target[:, 2], color="tab:orange", lw=1.2, ls="--")
        _grow_bounds(ax, target)
    robot_kwargs.setdefault("points_per_segment", 10)
    robot_kwargs.setdefault("n_around", 12)
    art = plot_robot(plan.robot, q_all[idx[0]], ax, tube=tube, disks=disks, tendons=tendons,
                     frames=frames, equal=False, **robot_kwargs)
    for k in idx[1:]:
        _grow_bounds(ax, art.points(q_all[k]))
    _grow_bounds(ax, tip)
    set_axes_equal(ax)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # fewer tick labels: text dominates a frame
        axis.set_major_locator(MaxNLocator(4))
    (trail,) = ax.plot(tip[:1, 0], tip[:1, 1], tip[:1, 2], color="k", lw=1.4)
    title = ax.set_title("")

    def draw(k: int) -> None:
        art.update(q_all[k])
        trail.set_data_3d(tip[:k + 1, 0], tip[:k + 1, 1], tip[:k + 1, 2])
        title.set_text(f"t = {t[k]:.2f} s")

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(idx), desc="rendering", unit="frame")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if suffix == ".gif":
            from PIL import Image

            images = []
            for k in idx:  # one draw per frame (Animation.save draws twice)
                draw(int(k))
                fig.canvas.draw()
                buf = np.asarray(fig.canvas.buffer_rgba())
                images.append(Image.fromarray(buf[..., :3].copy()).quantize(
                    colors=255, method=Image.Quantize.FASTOCTREE))
                if bar is not None:
                    bar.update(1)
            images[0].save(path, save_all=True, append_images=images[1:],
                           duration=max(int(round(1000.0 / fps)), 1), loop=0)
        else:
            from matplotlib.animation import FFMpegWriter

            writer = FFMpegWriter(fps=fps)
            with writer.saving(fig, str(path), dpi):
                for k in idx:
                    draw(int(k))
                    writer.grab_frame()
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if close:
            plt.close(fig)
    return AnimationResult(path=path, indices=idx, fps=float(fps), figure=fig, robot=art,
                           tip_trail=trail)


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

    def __init__(self, robot: Robot, mode: str, widget: Any, sliders: Tuple[Any, ...],
                 artists: RobotArtists, status: Any, image: Any, q: np.ndarray,
                 dpi: float = 80.0) -> None:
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
        """"config" (sliders per κ, φ) or "tendons" (sliders per tendon length)."""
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
        return self._artists.figure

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
                    self._q = np.asarray(self._robot.configuration(values, "segment", tolerance=1.0),
                                         dtype=float)
                    self._status.value = ("lengths not admissible (an inextensible segment "
                                          "keeps the mean tendon length, ERRATA S8): showing "
                                          "the least-squares fit")
                except ValueError as exc:
                    self._status.value = f"no configuration: {exc}"
                    return
        self._artists.update(self._q)
        self._refresh()


def interactive(robot: Robot, mode: str = "config", *, q0: Optional[Any] = None,
                continuous_update: bool = True, figsize: Tuple[float, float] = (6.0, 6.0),
                dpi: float = 80.0, **plot_kwargs: Any) -> InteractiveView:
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
        raise ImportError("tdcr.plot.interactive needs ipywidgets: "
                          "pip install 'tdcr[interactive]'") from exc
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
            sliders.append(widgets.FloatSlider(
                value=float(np.clip(q[2 * i], -lim, lim)), min=-lim, max=lim, step=lim / 200,
                description=f"κ{i + 1} [1/m]", continuous_update=continuous_update,
                readout_format=".2f", style=style, layout=layout))
            sliders.append(widgets.FloatSlider(
                value=float(np.clip(q[2 * i + 1], -math.pi, math.pi)), min=-math.pi,
                max=math.pi, step=math.pi / 180, description=f"φ{i + 1} [rad]",
                continuous_update=continuous_update, readout_format=".2f", style=style,
                layout=layout))
    else:
        lengths = np.asarray(robot.tendon_lengths(q, "segment"), dtype=float)
        j = 0
        for i, seg in enumerate(robot.segments):
            span = seg.tendon_radius * _kappa_limit(seg) * seg.length
            for b in range(seg.n_tendons):
                sliders.append(widgets.FloatSlider(
                    value=float(lengths[j]), min=seg.length - span, max=seg.length + span,
                    step=span / 400, description=f"l{i + 1}.{b + 1} [m]",
                    continuous_update=continuous_update, readout_format=".4f", style=style,
                    layout=layout))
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
