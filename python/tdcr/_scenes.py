"""Generated obstacle scenes that are feasible by construction (the planner benchmark's scenes).

A seeded scene is built in four steps (units SI: m, s, 1/m):

1. A robot of 4–6 segments (ℓ = 0.1 m, tendon radius 8 mm, outer radius 12 mm,
   |κ| ≤ 30 1/m) and a bent start q0 (curvature coordinates, |κ| ∈ [3, 12] 1/m per segment).
2. A smooth **reference motion** q_ref(u) = q0 + s(u)·Δ + b(u)·W over 10 s, with the quintic
   time law s(u) = 10u³ − 15u⁴ + 6u⁵ and the bump b(u) = 16u²(1 − u)² (zero velocity at both
   ends), |κ| ≤ 24 1/m throughout (drawn again until it holds). Δ ~ N(0, 1) per coordinate
   (1/m); W = N·w, w ~ N(0, 12²), with N the projector onto the null space of the tip's
   position Jacobian at q0: the bump swings the arm while the tip hardly moves, so the
   tip-only plan parts from the reference (a larger bump parts them more, and fewer draws
   are rejected in step 4 for want of room). Its tip positions, sampled every ``dt``, are
   the tip path.
3. The **tip-only plan** (minimum-norm damped least squares, ``method="paper"`` without
   characteristic points) along that path.
4. 1–3 obstacles (spheres and capsules) are put on the tip-only plan's backbone, at random
   samples and arc lengths (mid-segment points too; a capsule lies across the backbone,
   2–6 cm long), each as large as it can be (radius 4–20 mm) while every sample of the
   reference motion keeps ≥ 8 mm of clearance from it. The tip-only
   plan then collides (the obstacle contains one of its backbone points), while the reference
   motion proves the scene feasible: it follows the path exactly and keeps its clearance.
   Where too few obstacles fit, steps 2–4 are drawn again.

The reference clearance is the exact clearance of the whole backbone (its arcs,
:meth:`tdcr.Robot.clearance`) at every 0.02 s sample of the reference motion, required to be
≥ 8 mm. Candidate obstacle centres are drawn from the tip-only backbone sampled every 1 cm
of arc length and 0.1 s.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ._robot import Robot
from .obstacles import Capsule, Obstacle, Sphere

__all__ = ["CLEARANCE", "DURATION", "GeneratedScene", "generate"]

#: Clearance (m) the reference motion keeps from every obstacle.
CLEARANCE = 0.008
#: Duration (s) of every generated motion.
DURATION = 10.0
_SEG_LENGTH = 0.1
_OUTER = 0.012
_KMAX = 30.0
_SAMPLES = 501  # reference samples (every 0.02 s)
_POINTS = 10  # candidate backbone samples per segment: spacing 1 cm
_STRIDE = 5  # candidate samples in time: every 5th reference sample (0.1 s)
_MIN_RADIUS = 0.004
_BUMP = 12.0  # standard deviation (1/m) of the bump's null-space draw w
_TRIES = 30  # candidate centres tried per attempt
_MAX_RADIUS = 0.02


@dataclass(frozen=True)
class GeneratedScene:
    """A feasible-by-construction planning problem (see :func:`generate`).

    Fields: ``seed``; ``robot``; ``q0`` (2m,) start in [κ, φ] coordinates; ``tip_path``
    (T, 3) m sampled every ``dt`` s; ``obstacles``; ``q_reference`` (T, 2m) the reference
    motion in curvature coordinates [κx, κy, …] (1/m), whose tip is exactly ``tip_path``;
    ``reference_clearance`` (m), its smallest exact backbone clearance (≥ 8 mm by construction);
    ``tip_only_clearance`` (m), the smallest clearance of the tip-only plan (< 0: it
    collides)."""

    seed: int
    robot: Any
    q0: np.ndarray
    tip_path: np.ndarray
    dt: float
    obstacles: Tuple[Obstacle, ...]
    q_reference: np.ndarray
    reference_clearance: float
    tip_only_clearance: float

    def run(self, **options: Any) -> Any:
        """Plans the scene with :func:`tdcr.plan_dcm`; keyword arguments are its options
        (e.g. ``method="qp"``)."""
        from .planning import plan_dcm

        kw: dict = dict(dt=self.dt, obstacles=self.obstacles)
        kw.update(options)
        return plan_dcm(self.robot, self.q0, self.tip_path, **kw)


def _quintic(u: np.ndarray) -> np.ndarray:
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def _bump(u: np.ndarray) -> np.ndarray:
    return 16.0 * u**2 * (1.0 - u) ** 2


def _kappa(qc: np.ndarray) -> np.ndarray:
    """|κ| per segment of curvature-coordinate rows (..., 2m) → (..., m)."""
    return np.hypot(qc[..., 0::2], qc[..., 1::2])


@functools.lru_cache(maxsize=8)
def _time_law(n: int) -> Tuple[np.ndarray, np.ndarray]:
    """s(u) and b(u) as (n, 1) columns at n samples over DURATION (read-only, cached)."""
    u = (np.linspace(0.0, DURATION, n) / DURATION)[:, None]
    s, b = _quintic(u), _bump(u)
    s.setflags(write=False)
    b.setflags(write=False)
    return s, b


def _motion(coef: Tuple[np.ndarray, np.ndarray, np.ndarray], n: int) -> np.ndarray:
    """q_ref at n samples over DURATION, (n, 2m) curvature coordinates."""
    q0, delta, bump = coef
    s, b = _time_law(n)
    return q0 + s * delta + b * bump


def _within_bounds(coef: Tuple[np.ndarray, np.ndarray, np.ndarray], stride: int) -> bool:
    """0.5 < |κ| ≤ 0.8 κ_max at every ``stride``-th of the _SAMPLES reference samples."""
    q0, delta, bump = coef
    s, b = _time_law(_SAMPLES)
    k = _kappa(q0 + s[::stride] * delta + b[::stride] * bump)
    return bool(k.max() <= 0.8 * _KMAX and k.min() > 0.5)


def _reference(rng: np.random.Generator, robot: Any, m: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q0, Δ and W of a reference motion within 0.5 ≤ |κ| ≤ 0.8 κ_max (curvature
    coordinates). W lies in the null space of the tip's position Jacobian at q0, so the bump
    moves the arm more than the tip: that is where a tip-only plan parts from it."""
    while True:
        mag = rng.uniform(3.0, 12.0, m)
        ang = rng.uniform(-np.pi, np.pi, m)
        q0 = np.empty(2 * m)
        q0[0::2], q0[1::2] = mag * np.cos(ang), mag * np.sin(ang)
        jp = robot.jacobian(q0, coordinates="curvature")[:3]
        null = np.eye(2 * m) - np.linalg.pinv(jp) @ jp
        coef = (q0, rng.normal(0.0, 1.0, 2 * m), null @ rng.normal(0.0, _BUMP, 2 * m))
        # every 10th sample first: rows of the same grid, so a draw it rejects fails on all
        if _within_bounds(coef, 10) and _within_bounds(coef, 1):
            return coef


def _rooms(robot: Any, q_ref: np.ndarray, cores: List[tuple], stride: int) -> np.ndarray:
    """How much larger (m) each core obstacle tuple of radius 0 can grow while every
    ``stride``-th row of the reference motion q_ref (curvature coordinates) keeps CLEARANCE:
    its exact clearance there less CLEARANCE, all in one call. With stride > 1 an upper bound
    of the room over every row: a candidate it rejects has less room over all rows too."""
    d = robot._clearance(q_ref[::stride], cores, coordinates="curvature")
    return np.asarray(d["clearance"]).min(axis=0) - CLEARANCE


def _candidates(rng: np.random.Generator, plan_pts: np.ndarray, pool: np.ndarray) -> List[Tuple[np.ndarray, tuple]]:
    """_TRIES candidates (centre, core obstacle tuple of radius 0) on the tip-only backbone
    plan_pts (T, P, 3), each drawn with all its randomness up front: a point of the pool (flat
    indices), a sphere or (even odds) a capsule across the backbone there, its axis ⟂ to the
    local tangent and its half-length 1–3 cm."""
    picks = rng.integers(len(pool), size=_TRIES)
    capsule = rng.uniform(size=_TRIES) >= 0.5
    normals = rng.normal(size=(_TRIES, 3))
    halves = rng.uniform(0.01, 0.03, _TRIES)
    ti, pi = np.unravel_index(pool[picks], plan_pts.shape[:2])
    centres = plan_pts[ti, pi]
    # every candidate's capsule axis at once (the spheres' are computed and not used)
    tangent = plan_pts[ti, np.minimum(pi + 1, plan_pts.shape[1] - 1)] - plan_pts[ti, pi - 1]
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    axis = np.cross(tangent, normals)
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    ends = halves[:, None] * axis
    out: List[Tuple[np.ndarray, tuple]] = []
    for k in range(_TRIES):
        c = centres[k]
        core = ("capsule", c - ends[k], c + ends[k], 0.0) if capsule[k] else ("sphere", c, 0.0)
        out.append((c, core))
    return out


def _place(
    rng: np.random.Generator,
    robot: Any,
    plan_pts: np.ndarray,
    ref_pts: np.ndarray,
    q_ref: np.ndarray,
    n_obstacles: int,
) -> Tuple[Tuple[Obstacle, ...], float]:
    """Obstacles on the tip-only backbone (T, P, 3) away from the reference motion q_ref (all
    samples; ref_pts its backbone points at the same arc lengths), and the reference's exact
    clearance from them (m; inf without any): each one's exact clearance at radius 0 (over
    every row of q_ref) less its radius, which is at most that less CLEARANCE.

    The candidates (:func:`_candidates`) are taken in the order drawn: one is placed if its
    room is ≥ _MIN_RADIUS (first bounded at every 50th row for all of them in one call, then
    exact over every row, a few candidates per call) and its centre is ≥ 3 cm from those
    placed; it gets the radius of its room, up to _MAX_RADIUS."""
    _t_len, p_len, _ = plan_pts.shape
    # the reference must keep CLEARANCE + its outer radius
    keep = CLEARANCE + _OUTER
    # candidates where the two motions part most at the same time and arc length (an upper
    # bound of the room there), away from the base and the tip
    d = plan_pts - ref_pts
    gap = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])  # = norm(d, axis=2)
    gap[:, : p_len // 5] = 0.0
    gap[:, -1] = 0.0
    order = np.flatnonzero(gap > keep + _MIN_RADIUS)
    order = order[np.argsort(gap.flat[order])[::-1]]
    if len(order) == 0:
        return (), float("inf")
    cands = _candidates(rng, plan_pts, order[: max(1, len(order) // 4)])
    coarse = _rooms(robot, q_ref, [core for _, core in cands], 50)
    open_ = [k for k in range(_TRIES) if coarse[k] >= _MIN_RADIUS]
    obstacles: List[Obstacle] = []
    used: List[np.ndarray] = []
    room: Dict[int, float] = {}
    ref_clearance = float("inf")

    def free(k: int) -> bool:
        return all(np.linalg.norm(cands[k][0] - c) >= 0.03 for c in used)

    for pos, k in enumerate(open_):
        if len(obstacles) == n_obstacles:
            break
        if not free(k):
            continue
        if k not in room:  # the exact room of the next few free candidates, in one call
            batch = [j for j in open_[pos:] if free(j)][: n_obstacles - len(obstacles)]
            room.update(zip(batch, _rooms(robot, q_ref, [cands[j][1] for j in batch], 1).tolist()))
        if room[k] < _MIN_RADIUS:
            continue
        centre, core = cands[k]
        radius = min(room[k], _MAX_RADIUS)
        obstacles.append(Sphere(centre, radius) if core[0] == "sphere" else Capsule(core[1], core[2], radius))
        used.append(centre)
        # the clearance of a sphere or capsule of radius r is that at radius 0 less r
        ref_clearance = min(ref_clearance, room[k] + CLEARANCE - radius)
    return tuple(obstacles), ref_clearance


def _clearance(robot: Any, q: np.ndarray, obstacles: Tuple[Obstacle, ...]) -> float:
    """Smallest exact clearance (m) of the whole backbone over all rows of q (curvature)."""
    return robot.clearance(q, obstacles, coordinates="curvature").min_clearance


def generate(seed: int, *, dt: float = 0.02, n_obstacles: Optional[int] = None) -> GeneratedScene:
    """A seeded scene, feasible by construction (see the module docstring): the same seed
    gives the same scene; ``dt`` (s) only changes the sampling of the same continuous motion
    (for dt-independence tests). ``n_obstacles``: 1–3 (random by default)."""
    from . import _core
    from .planning import plan_dcm

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer ≥ 0, got {seed!r}")
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and 0.0 < dt <= 0.1):
        raise ValueError(f"dt: expected a number in (0, 0.1] s, got {dt!r}")
    steps = DURATION / dt
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ValueError(f"dt: must divide the duration {DURATION} s evenly, got {dt!r}")
    if n_obstacles is not None and n_obstacles not in (1, 2, 3):
        raise ValueError(f"n_obstacles: expected 1, 2 or 3, got {n_obstacles!r}")
    # the geometry is drawn at a fixed 0.02 s grid so that every dt gives the same scene
    rng = np.random.default_rng([20261216, int(seed)])
    m = int(rng.integers(4, 7))
    robot = Robot.uniform(m, _SEG_LENGTH, 0.008, radius=_OUTER, max_curvature=_KMAX)
    n_obs = int(rng.integers(1, 4)) if n_obstacles is None else n_obstacles
    for attempt in range(60):
        if n_obstacles is None and attempt in (15, 30):
            n_obs = max(1, n_obs - 1)  # a short arm may not have room for three
        coef = _reference(rng, robot, m)
        q_ref = _motion(coef, _SAMPLES)
        frames = robot.forward(q_ref, coordinates="curvature")
        path = np.ascontiguousarray(frames[:, -1, :3, 3])
        q0 = _core.to_kappa_phi(q_ref[0])
        free = plan_dcm(robot, q0, path, dt=0.02, method="paper")
        if free.max_tip_position_error > 1e-4:
            continue  # a reference that even the unobstructed tip-only plan cannot follow
        q_free = _core.to_curvature(free.q)
        rows = np.concatenate([q_free[::_STRIDE], q_ref[::_STRIDE]])
        pts = robot.backbone(rows, _POINTS, coordinates="curvature")
        plan_pts, ref_pts = pts[: len(pts) // 2], pts[len(pts) // 2 :]
        obstacles, ref_clearance = _place(rng, robot, plan_pts, ref_pts, q_ref, n_obs)
        if len(obstacles) < n_obs:
            continue
        # without characteristic points the tip-only plan does not depend on the obstacles
        # (only its substeps might): the plan without them is the plan with them, and it
        # collides (each obstacle contains one of its backbone points; checked all the same,
        # on the rows the centres were drawn from: a collision there is one of the plan)
        tip_only = robot.clearance(q_free[::_STRIDE], obstacles, coordinates="curvature").min_clearance
        if tip_only >= 0.0:  # pragma: no cover - impossible by construction
            continue
        break
    else:  # pragma: no cover - every seed tried so far succeeds within a few attempts
        raise RuntimeError(f"seed {seed}: no feasible scene found")
    if round(steps) + 1 != len(q_ref):  # resample the same reference at dt
        q_ref = _motion(coef, round(steps) + 1)
        path = np.ascontiguousarray(robot.forward(q_ref, coordinates="curvature")[:, -1, :3, 3])
        ref_clearance = _clearance(robot, q_ref, obstacles)
    for a in (q0, path, q_ref):
        a.setflags(write=False)
    return GeneratedScene(
        seed=int(seed),
        robot=robot,
        q0=q0,
        tip_path=path,
        dt=float(dt),
        obstacles=obstacles,
        q_reference=q_ref,
        reference_clearance=ref_clearance,
        tip_only_clearance=tip_only,
    )
