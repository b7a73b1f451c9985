"""Generated goal-directed planning scenes (for :func:`tdcr.plan_to`), feasible by
construction, and infeasible ones with the reason they must fail with.

A feasible scene (units SI: m, 1/m, rad):

1. A robot of 3–5 segments (ℓ = 0.1 m, tendon radius 8 mm, outer radius 12 mm) with a bend
   limit |κℓ| ≤ 1.6–2.4 rad.
2. A start q_s, a via q_v and a goal q_g drawn within 0.8 of the curvature limits
   (curvature-vector coordinates); the **hidden reference motion** goes straight (in those
   coordinates) q_s → q_v → q_g, so it keeps every limit (the curvature disks are convex).
3. One **blocking** obstacle: a sphere centred on the straight tip line from the start's tip
   to the goal's tip, or on the backbone of the straight C-space motion q_s → q_g, as large as
   it can be (up to 3 cm) while the reference motion keeps ≥ 8 mm of clearance; then 0–2
   distractor spheres elsewhere in the workspace under the same rule.
4. The goal is the goal's tip position (3,), its tip pose (4, 4) or q_g itself (2m,), in
   turn.

A **hard** scene (``goal_scenes(n, seed, hard=True)``, another random stream) blocks more:
up to four well-separated blocking spheres on the straight tip line and on the straight
motion's backbone (each as large as the reference allows, up to 3 cm), then 6–10 spheres
close around the reference motion (on the backbones of reference configurations pushed
aside, as large as the reference allows, up to 3 cm): a corridor, so that neither straight
way nor most detours are free.

The reference clearance is the exact clearance of the whole backbone (its arcs,
:meth:`tdcr.Robot.clearance`) at samples along the motion no more than 4 mm of backbone
displacement apart (by the displacement bound of ``src/search/certify.rs``), and required to
exceed 8 mm plus half that spacing, so that the continuous reference motion keeps 8 mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Optional, Tuple

import numpy as np

from ._robot import Robot
from .obstacles import Obstacle, Sphere

__all__ = ["GoalScene", "goal_scenes", "infeasible_goal_scenes"]

CLEARANCE = 0.008
_L = 0.1
_OUTER = 0.012
_PTS = 20  # backbone points per segment: 5 mm apart
_STEP = 0.004  # largest displacement bound between reference samples (m)
_KEEP = CLEARANCE + 0.5 * _STEP  # clearance (m) every reference sample keeps
_MIN_R, _MAX_R = 0.006, 0.03
KINDS = ("position", "pose", "config")
_SHAVE = 1e-6  # m off a hard scene's sphere radius, so that rounding keeps the reference's _KEEP


@dataclass(frozen=True)
class GoalScene:
    """A goal-directed planning problem. ``q0`` (2m,) and a configuration ``goal`` are in
    curvature coordinates [κx1, κy1, …]; ``goal`` is (3,), (4, 4) or (2m,) by ``goal_kind``.
    ``q_reference`` (T, 2m): the hidden reference motion (feasible scenes; empty otherwise),
    ``reference_clearance`` its smallest exact backbone clearance (m); ``blocking``: ``"tip_line"`` or
    ``"straight_motion"``, what the first obstacle blocks; ``expected_reason``: the start of
    the reason an infeasible scene must fail with (None for a feasible one)."""

    seed: int
    robot: Any
    q0: np.ndarray
    goal: np.ndarray
    goal_kind: str
    obstacles: Tuple[Obstacle, ...]
    q_reference: np.ndarray
    reference_clearance: float
    blocking: str
    expected_reason: Optional[str] = None

    @property
    def feasible(self) -> bool:
        return self.expected_reason is None

    def run(self, **options: Any) -> Any:
        """Plans the scene with :func:`tdcr.plan_to` (options passed on)."""
        from .goal import plan_to

        kw: dict = dict(obstacles=self.obstacles, coordinates="curvature")
        kw.update(options)
        return plan_to(self.robot, self.q0, self.goal, **kw)


def _weights(m: int) -> np.ndarray:
    """Displacement bound of the tip per unit |δκ_j| (m²): ℓ²/2 + ℓ·(L − e_j)."""
    ends = _L * np.arange(1, m + 1)
    return 0.5 * _L**2 + _L * (m * _L - ends)


def _line(robot: Any, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Samples of the straight motion qa → qb, at most _STEP of displacement bound apart."""
    m = robot.n_segments
    d = np.hypot(*(qb - qa).reshape(m, 2).T) @ _weights(m)
    k = max(2, int(np.ceil(d / _STEP)) + 1)
    u = np.linspace(0.0, 1.0, k)[:, None]
    return qa + u * (qb - qa)


def _points(robot: Any, q: np.ndarray) -> np.ndarray:
    return robot.backbone(q, _PTS, coordinates="curvature").reshape(-1, 3)


def _room(robot: Any, centres: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Per centre (K, 3): the radius (m) a sphere there may have while every row of the
    reference ref (curvature coordinates) keeps _KEEP, by the exact backbone clearance."""
    spheres = [("sphere", c, 0.0) for c in centres]
    d = robot._clearance(ref, spheres, coordinates="curvature")["clearance"]
    return d.min(axis=0) - _KEEP


def _config(rng: np.random.Generator, limits: np.ndarray, scale: float) -> np.ndarray:
    r = scale * limits * np.sqrt(rng.uniform(size=len(limits)))
    a = rng.uniform(-np.pi, np.pi, len(limits))
    q = np.empty(2 * len(limits))
    q[0::2], q[1::2] = r * np.cos(a), r * np.sin(a)
    return q


def _candidates(robot: Any, qs: np.ndarray, qg: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Centres on the straight tip line and on the straight motion's backbone, and which."""
    a = robot.forward(qs, coordinates="curvature")[-1, :3, 3]
    b = robot.forward(qg, coordinates="curvature")[-1, :3, 3]
    line = a + np.linspace(0.15, 0.85, 9)[:, None] * (b - a)
    qline = qs + np.linspace(0.2, 0.8, 7)[:, None] * (qg - qs)
    motion = robot.backbone(qline, 4, coordinates="curvature")[:, 2:, :].reshape(-1, 3)
    return np.vstack([line, motion]), np.array(["tip_line"] * len(line) + ["straight_motion"] * len(motion))


def _blockers(robot: Any, qs: np.ndarray, qg: np.ndarray, ref: np.ndarray, k: int) -> Tuple[List[Sphere], str]:
    """Up to k blocking spheres, at least 4 cm apart, largest room first (hard scenes)."""
    cand, kind = _candidates(robot, qs, qg)
    room = _room(robot, cand, ref)
    out: List[Sphere] = []
    what = ""
    for i in np.argsort(-room):
        if len(out) >= k or room[i] < _MIN_R:
            break
        if any(np.linalg.norm(cand[i] - np.asarray(o.center)) < 0.04 for o in out):
            continue
        out.append(Sphere(cand[i], float(min(room[i] - _SHAVE, _MAX_R))))
        what = what or str(kind[i])
    return out, what


def _blocker(
    rng: np.random.Generator, robot: Any, qs: np.ndarray, qg: np.ndarray, ref: np.ndarray
) -> Tuple[Optional[Sphere], str]:
    """A sphere on the straight tip line or on the straight motion's backbone (either first,
    at random), as large as the reference allows."""
    kinds = ["tip_line", "straight_motion"]
    if rng.uniform() < 0.5:
        kinds.reverse()
    for kind in kinds:
        if kind == "tip_line":
            a = robot.forward(qs, coordinates="curvature")[-1, :3, 3]
            b = robot.forward(qg, coordinates="curvature")[-1, :3, 3]
            cand = a + np.linspace(0.25, 0.75, 7)[:, None] * (b - a)
        else:
            qline = qs + np.linspace(0.3, 0.7, 5)[:, None] * (qg - qs)
            pts = robot.backbone(qline, 4, coordinates="curvature")
            cand = pts[:, 2:, :].reshape(-1, 3)  # away from the base
        room = _room(robot, cand, ref)
        best = int(np.argmax(room))
        if room[best] >= _MIN_R:
            return Sphere(cand[best], float(min(room[best], _MAX_R))), kind
    return None, ""


def _distractors(
    rng: np.random.Generator,
    robot: Any,
    limits: np.ndarray,
    ref: np.ndarray,
    used: List[Sphere],
    k: int,
) -> List[Sphere]:
    out: List[Sphere] = []
    for _ in range(20 * k):
        if len(out) >= k:
            break
        pts = _points(robot, _config(rng, limits, 1.0))
        c = pts[rng.integers(len(pts) // 3, len(pts))]
        if any(np.linalg.norm(c - np.asarray(o.center)) < 0.04 for o in used + out):
            continue
        room = _room(robot, c[None, :], ref)[0]
        if room >= _MIN_R:
            out.append(Sphere(c, float(min(room, 0.02))))
    return out


def _corridor(
    rng: np.random.Generator, robot: Any, limits: np.ndarray, ref: np.ndarray, used: List[Sphere], k: int
) -> List[Sphere]:
    """Up to k spheres close around the reference motion (hard scenes): centred on the
    backbone of a reference configuration pushed aside by up to 0.35 of the curvature limits,
    each as large as the reference allows (up to 3 cm), at least 3 cm apart."""
    out: List[Sphere] = []
    for _ in range(30 * k):
        if len(out) >= k:
            break
        q = ref[rng.integers(len(ref))] + _config(rng, limits, 0.35)
        pts = _points(robot, q)
        c = pts[rng.integers(len(pts) // 4, len(pts))]
        if any(np.linalg.norm(c - np.asarray(o.center)) < 0.03 for o in used + out):
            continue
        room = _room(robot, c[None, :], ref)[0]
        if room >= _MIN_R:
            out.append(Sphere(c, float(min(room - _SHAVE, _MAX_R))))
    return out


def _reference_clearance(robot: Any, q: np.ndarray, obstacles: Tuple[Obstacle, ...]) -> float:
    """Smallest exact backbone clearance (m) over the rows of q (curvature coordinates)."""
    return robot.clearance(q, obstacles, coordinates="curvature").min_clearance


def _goal_of(robot: Any, qg: np.ndarray, kind: str) -> np.ndarray:
    if kind == "config":
        return qg.copy()
    t = robot.forward(qg, coordinates="curvature")[-1]
    return t[:3, 3].copy() if kind == "position" else t.copy()


def _scene(seed: int, index: int, hard: bool = False) -> GoalScene:
    rng = np.random.default_rng([20261224, seed, index, 1] if hard else [20261224, seed, index])
    m = int(rng.integers(3, 6))
    robot = Robot.uniform(m, _L, 0.008, radius=_OUTER, max_bend=float(rng.uniform(1.6, 2.4)))
    limits = np.array([s.curvature_limit() for s in robot.segments])
    kind = KINDS[index % 3]
    for _ in range(200):
        qs, qv, qg = (_config(rng, limits, 0.8) for _ in range(3))
        ref = np.vstack([_line(robot, qs, qv), _line(robot, qv, qg)[1:]])
        ref_pts = _points(robot, ref)
        if ref_pts[:, 2].min() < 0.0:
            continue  # keep the arm above the base plane
        if hard:
            blocks, what = _blockers(robot, qs, qg, ref, 4)
            if len(blocks) < 2:
                continue
            more = _corridor(rng, robot, limits, ref, blocks, int(rng.integers(6, 11)))
        else:
            block, what = _blocker(rng, robot, qs, qg, ref)
            if block is None:
                continue
            blocks = [block]
            more = _distractors(rng, robot, limits, ref, blocks, int(rng.integers(0, 3)))
        obstacles: Tuple[Obstacle, ...] = tuple(blocks + more)
        clear = _reference_clearance(robot, ref, obstacles)
        if clear < _KEEP:
            continue
        for a in (qs, ref):
            a.setflags(write=False)
        goal = _goal_of(robot, qg, kind)
        goal.setflags(write=False)
        return GoalScene(seed, robot, qs, goal, kind, obstacles, ref, clear, what)
    raise RuntimeError(f"seed {seed}, scene {index}: no feasible scene found")  # pragma: no cover


def goal_scenes(n: int, seed: int, hard: bool = False) -> List[GoalScene]:
    """``n`` feasible goal scenes (see the module docstring; ``hard``: the hard ones, several
    blocking obstacles); the same (n, seed, hard) gives the same scenes, and scene i does not
    depend on n."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n: expected an integer ≥ 0, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer ≥ 0, got {seed!r}")
    return [_scene(int(seed), i, bool(hard)) for i in range(int(n))]


def infeasible_goal_scenes(seed: int) -> List[GoalScene]:
    """Three scenes :func:`tdcr.plan_to` must refuse, each with its ``expected_reason``: a
    goal tip inside an obstacle, a goal beyond reach, a start in collision (built from the
    feasible scene ``seed``)."""
    base = _scene(int(seed), 0)
    robot, q0 = base.robot, base.q0
    empty = np.zeros((0, robot.n_config))
    tip = robot.forward(base.q_reference[-1], coordinates="curvature")[-1, :3, 3]
    inside = Sphere(tip, 0.015)
    far = np.array([0.0, 0.0, 1.5 * robot.n_segments * _L])
    mid = robot.backbone(q0, 2, coordinates="curvature")[robot.n_segments]
    on_start = Sphere(mid, 0.01)
    mk = lambda goal, obs, why: GoalScene(int(seed), robot, q0, goal, "position", obs, empty, float("nan"), "", why)  # noqa: E731
    return [
        mk(tip, base.obstacles + (inside,), "goal inside an obstacle"),
        mk(far, base.obstacles, "goal unreachable"),
        mk(tip, (on_start,), "start in collision"),
    ]
