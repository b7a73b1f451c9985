"""Geometry of a robot drawing and of obstacles, shared by :mod:`tdcr.plot` (matplotlib) and
:mod:`tdcr.viz` (plotly): sample points only, numpy and the core, no drawing library.

The disks, holes and tube are placed with the physical (parallel-transported, torsion-free)
disk frames, ``frame_at(q, s)`` at the disk arc lengths. For a robot in the paper's convention
those are the torsion-free frames of the cumulative angles ψ_i = φ_1 + … + φ_i (ERRATA E17), so
the drawing shows the real disks while the triads show the robot's own (rolled) frames Σ_k.
Tendon j of segment i runs through the hole (R_i cos β_ij, R_i sin β_ij, 0) of every disk from
the base disk to the end disk of segment i: in straight chords between disks when the segment
has ``disks``, along the arc otherwise. ``disk_model="chain"`` places the disks by the discrete
disk chain of ERRATA E7 instead (:meth:`tdcr.Robot.disk_frames`), whose chords have exactly the
modelled tendon lengths. Lengths in m.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from ._robot import Robot
from ._twin import to_torsion_free, twin
from .obstacles import Box, Capsule, Sphere

Obstacle = Union[Sphere, Capsule, Box]

_DEFAULT_DISKS = 5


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
    return twin(robot), to_torsion_free(q, robot.convention)


def _check_q(robot: Robot, q: Any) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (robot.n_config,):
        raise ValueError(f"q: expected shape ({robot.n_config},) [κ1, φ1, …] in 1/m and rad, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("q: must be finite")
    return arr


class _RobotGeometry:
    """Sample points of a robot drawing, recomputed for each configuration."""

    def __init__(
        self,
        robot: Robot,
        *,
        points_per_segment: int,
        n_around: int,
        disks_per_segment: Optional[int],
        frame_length: Optional[float],
        disk_model: str = "arc",
    ) -> None:
        if disk_model not in ("arc", "chain"):
            raise ValueError(f"disk_model: expected 'arc' or 'chain', got {disk_model!r}")
        self.robot = robot
        segs = list(robot.segments)
        self.lengths = np.array([s.length for s in segs])
        self.starts = np.concatenate([[0.0], np.cumsum(self.lengths)[:-1]])
        self.total = float(np.sum(self.lengths))
        self.radii = [s.radius for s in segs]
        self.disk_radii = [s.radius if s.radius is not None else 1.3 * s.tendon_radius for s in segs]
        self.n_disks = [int(s.disks) if s.disks else int(disks_per_segment or _DEFAULT_DISKS) for s in segs]
        self.chords = [bool(s.disks) for s in segs]
        self.chain = disk_model == "chain"
        if self.chain:
            if not all(self.chords):  # one count for all: disk_frames takes a single n
                n = int(disks_per_segment or _DEFAULT_DISKS)
                self.n_disks = [n] * len(segs)
            self.chords = [True] * len(segs)
        pps = max(int(points_per_segment), 2)
        self.tube_s = [s0 + ell * np.linspace(0.0, 1.0, pps + 1) for s0, ell in zip(self.starts, self.lengths)]
        self.disk_s = [
            s0 + ell * np.arange(1, n + 1) / n for s0, ell, n in zip(self.starts, self.lengths, self.n_disks)
        ]
        theta = np.linspace(0.0, 2.0 * np.pi, max(int(n_around), 3) + 1)
        self.ring = np.stack([np.cos(theta), np.sin(theta)], axis=1)  # (n_around+1, 2)
        self.disk_ring = np.stack([np.cos(theta[:-1]), np.sin(theta[:-1])], axis=1)
        # Tendons: (segment it ends in, hole offset (2,) in disk frames).
        self.tendons: List[Tuple[int, np.ndarray]] = []
        for i, s in enumerate(segs):
            for beta in s.tendon_angles:
                self.tendons.append((i, s.tendon_radius * np.array([math.cos(beta), math.sin(beta)])))
        # Arc lengths a tendon passes within segment k (chords between disks, or the arc).
        self.route_s = [
            np.concatenate([[s0], ds]) if chord else ts
            for s0, ds, chord, ts in zip(self.starts, self.disk_s, self.chords, self.tube_s)
        ]
        self.frame_length = float(frame_length) if frame_length is not None else 0.3 * float(np.min(self.lengths))

    def frames(self, robot: Robot, q: np.ndarray, s: np.ndarray) -> np.ndarray:
        s = np.clip(s, 0.0, robot.total_length)
        return np.stack([robot.frame_at(q, float(x)) for x in s])

    def compute(self, q: np.ndarray, *, quads: bool = True, disks: bool = True, tendons: bool = True) -> Dict[str, Any]:
        """The sample points at ``q``; ``quads``, ``disks``, ``tendons`` False skip the tube's
        quads and normals, the disks, the tendons (their entries are then empty or None)."""
        phys, qp = _physical(self.robot, q)
        tube_f = [self.frames(phys, qp, s) for s in self.tube_s]
        if not (disks or tendons):
            route_f, base, disk_f = [], None, []
        elif self.chain:  # the discrete disk chain of ERRATA E7 (the MuJoCo model)
            declared = [s.disks for s in phys.segments]
            chain = phys.disk_frames(qp) if declared == self.n_disks else phys.disk_frames(qp, self.n_disks[0])
            ends = np.cumsum([0] + self.n_disks)
            base = chain[:1]
            disk_f = [chain[1 + a : 1 + b] for a, b in zip(ends[:-1], ends[1:])]
            route_f = [np.concatenate([chain[a : a + 1], f]) for a, f in zip(ends[:-1], disk_f)]
        else:
            route_f = [
                tf if not chord else self.frames(phys, qp, s) for tf, chord, s in zip(tube_f, self.chords, self.route_s)
            ]
            base = phys.frame_at(qp, 0.0)[None]
            disk_f = [self.frames(phys, qp, s) for s in self.disk_s] if disks else []
        out: Dict[str, Any] = {"centerline": [f[:, :3, 3] for f in tube_f]}
        tubes: List[Optional[np.ndarray]] = []
        normals: List[Optional[np.ndarray]] = []
        grids: List[Optional[np.ndarray]] = []
        for f, r in zip(tube_f, self.radii):
            if r is None:
                tubes.append(None)
                normals.append(None)
                grids.append(None)
                continue
            radial = (
                self.ring[None, :, 0, None] * f[:, None, :3, 0] + self.ring[None, :, 1, None] * f[:, None, :3, 1]
            )  # (n_s, n_ar, 3)
            grid = f[:, None, :3, 3] + r * radial
            grids.append(grid)
            tubes.append(_grid_quads(grid) if quads else None)
            normals.append(_unit(_grid_quads(radial).mean(axis=1)) if quads else None)
        # tube_grid: (n_s, n_around + 1, 3) rings along each segment, the last column closing
        # the ring (a copy of the first)
        out["tube"], out["tube_normals"], out["tube_grid"] = tubes, normals, grids
        disk_pts = []
        all_disk_f = [np.concatenate([base, disk_f[0]])] + disk_f[1:] if disks else []
        for f, r in zip(all_disk_f, self.disk_radii):
            ring = (
                self.disk_ring[None, :, 0, None] * f[:, None, :3, 0]
                + self.disk_ring[None, :, 1, None] * f[:, None, :3, 1]
            )
            disk_pts.append(f[:, None, :3, 3] + r * ring)  # (n_disks, n_ring, 3)
        out["disks"] = disk_pts
        tendon_pts = []
        for seg, hole in self.tendons if tendons else ():
            pts = []
            for k in range(seg + 1):
                f = route_f[k] if k == 0 else route_f[k][1:]
                pts.append(f[:, :3, 3] + hole[0] * f[:, :3, 0] + hole[1] * f[:, :3, 1])
            tendon_pts.append(np.concatenate(pts))
        out["tendons"] = tendon_pts
        sig = self.robot.forward(q)
        o = sig[:, :3, 3]
        axes = np.stack(
            [np.stack([o, o + self.frame_length * sig[:, :3, a]], axis=1) for a in range(3)], axis=1
        )  # (m+1, 3, 2, 3)
        out["frames"] = axes
        return out


def _geometry_points(geo: Dict[str, Any]) -> np.ndarray:
    pts = [c for c in geo["centerline"]]
    pts += [t.reshape(-1, 3) for t in geo["tube"] if t is not None]
    pts += [d.reshape(-1, 3) for d in geo["disks"]]
    pts.append(geo["frames"].reshape(-1, 3))
    return np.concatenate(pts)


# --------------------------------------------------------------------------------------------
# Obstacles
# --------------------------------------------------------------------------------------------


def _obstacle_mesh(obs: Obstacle, resolution: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quads (N, 4, 3), outward unit normals (N, 3) and bounding points of an obstacle."""
    n = max(int(resolution), 6)
    if isinstance(obs, Sphere):
        u = np.linspace(0.0, 2.0 * np.pi, n + 1)
        v = np.linspace(-0.5 * np.pi, 0.5 * np.pi, n // 2 + 1)
        d = np.stack(
            [
                np.cos(v)[:, None] * np.cos(u)[None],
                np.cos(v)[:, None] * np.sin(u)[None],
                np.sin(v)[:, None] * np.ones_like(u)[None],
            ],
            axis=-1,
        )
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
        lat = np.concatenate([np.linspace(-0.5 * np.pi, 0.0, half), np.linspace(0.0, 0.5 * np.pi, half)])
        centers = np.concatenate([np.repeat(a[None], half, 0), np.repeat(b[None], half, 0)])
        d = (
            np.cos(lat)[:, None, None] * (np.cos(u)[None, :, None] * e1 + np.sin(u)[None, :, None] * e2)
            + np.sin(lat)[:, None, None] * e3
        )
        quads = _grid_quads(centers[:, None] + r * d)
        normals = _unit(_grid_quads(d).mean(axis=1))
        bounds = np.array([np.minimum(a, b) - r, np.maximum(a, b) + r])
        return quads, normals, bounds
    if isinstance(obs, Box):
        R = np.asarray(obs.rotation)
        h = np.asarray(obs.half_extents)
        c = np.asarray(obs.center)
        faces: List[np.ndarray] = []
        outward: List[np.ndarray] = []
        for ax_i in range(3):
            j, k = [x for x in range(3) if x != ax_i]
            for sign in (-1.0, 1.0):
                local = []
                for sj, sk in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    p = np.zeros(3)
                    p[ax_i], p[j], p[k] = sign * h[ax_i], sj * h[j], sk * h[k]
                    local.append(p)
                faces.append(c + np.array(local) @ R.T)
                outward.append(sign * R[:, ax_i])
        quads_a = np.array(faces)
        return quads_a, np.array(outward), quads_a.reshape(-1, 3)
    raise TypeError(f"obstacle: expected tdcr.Sphere, Capsule or Box, got {type(obs).__name__}")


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
