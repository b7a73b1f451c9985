"""Goal-directed planning: :func:`plan_to` finds a collision-free whole-arm motion from q0 to
a goal (a tip position, a tip pose or a configuration). Units are SI: m, s, rad, 1/m.

The search runs in the Rust core (``src/search/``) with the GIL released: RRT-Connect in
curvature-vector coordinates between q0 and collision-free IK solutions of the goal, every
edge *certified* collision-free by adaptive bisection on a sound bound of how far the
backbone can move (not checked at a fixed resolution), then shortcut, time-parametrised
under ``max_curvature_rate`` (and ``max_tip_speed``) and sampled every ``dt``.
"""

from __future__ import annotations

import secrets
import time
from typing import Any, Dict, List, Literal, Optional, Sequence

import numpy as np

from . import _core
from ._twin import to_torsion_free
from ._twin import twin as torsion_free_twin
from ._validate import integer, real_array, real_scalar
from .obstacles import Obstacle
from .planning import MAX_CURVATURE_RATE, ORIENTATION_TOLERANCE, Plan, _obstacle_tuple, _readonly, _user_q

__all__ = ["GOAL_TOLERANCE", "plan_to", "plan_to_many"]

#: Default ``goal_tolerance`` of :func:`plan_to` (m).
GOAL_TOLERANCE: float = _core.GOAL_TOLERANCE
# The other defaults of plan_to and plan_to_many, the core's (src/search/mod.rs)
_TIME_LIMIT: float = _core.GOAL_TIME_LIMIT  # s
_MARGIN: float = _core.GOAL_MARGIN  # m, the clearance every valid state keeps
_MAX_SAMPLE_STEP: float = _core.GOAL_MAX_SAMPLE_STEP  # m, the largest backbone motion between samples
_IK_ATTEMPTS: int = _core.GOAL_IK_ATTEMPTS
_GOAL_CONFIGS: int = _core.GOAL_CONFIGS


def _goal_array(robot: Any, goal: Any, coordinates: str) -> np.ndarray:
    g = real_array("goal", goal)
    n = robot.n_config
    if g.shape not in ((3,), (4, 4), (n,)):
        raise ValueError(
            f"goal: expected shape (3,) tip position, (4, 4) tip pose or ({n},) configuration, got {g.shape}"
        )
    if not np.all(np.isfinite(g)):
        raise ValueError("goal: must be finite")
    if g.shape == (4, 4) and robot.convention == "paper":
        raise ValueError(
            "goal: a tip pose cannot be planned for a paper-convention robot: plan_to plans its "
            "torsion-free twin (the same backbone), whose tip frame differs from the paper's by "
            "the roll ψ_m = φ_1 + … + φ_m (ERRATA E17); give a tip position or a configuration, "
            "or use convention='torsion_free'"
        )
    if g.shape == (n,):
        g = _core_q(robot, g, coordinates)
    return np.ascontiguousarray(g, dtype=np.float64)


def _core_robot(robot: Any) -> Any:
    """The robot the core plans: itself if torsion-free, else its torsion-free twin (same
    segments, the same backbone for ψ_i = φ_1 + … + φ_i, ERRATA E17). A paper-convention robot
    with stroke ranges is refused: the paper's tendon law (relative φ) differs from the twin's."""
    if robot.convention != "paper":
        return robot
    if any(seg.stroke is not None for seg in robot.segments):
        raise ValueError(
            "robot: a paper-convention robot with stroke ranges cannot be planned by plan_to: it "
            "plans the torsion-free twin, whose tendon lengths differ from the paper law's "
            "(relative φ, ERRATA E17.1); use convention='torsion_free'"
        )
    return torsion_free_twin(robot)


def _core_q(robot: Any, q: np.ndarray, coordinates: str) -> np.ndarray:
    """Configurations (…, 2m) of ``robot`` in ``coordinates`` as the core's curvature vectors
    (of the twin for a paper-convention robot: x_i = κ_i (cos ψ_i, sin ψ_i))."""
    if robot.convention != "paper":
        return np.asarray(_core.to_curvature(q) if coordinates == "kappa_phi" else q, dtype=np.float64)
    kp = q if coordinates == "kappa_phi" else _core.to_kappa_phi(q)
    return np.asarray(_core.to_curvature(to_torsion_free(kp, "paper")), dtype=np.float64)


def _obstacles(obstacles: Any) -> tuple:
    try:
        return tuple(obstacles)
    except TypeError:
        raise TypeError("obstacles: expected a sequence of tdcr.Sphere, tdcr.Capsule or tdcr.Box") from None


def _options(
    *,
    time_limit: float = _TIME_LIMIT,
    seed: Optional[int] = None,
    goal_tolerance: float = GOAL_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
    margin: float = _MARGIN,
    max_curvature_rate: float = MAX_CURVATURE_RATE,
    max_tip_speed: Optional[float] = None,
    dt: Optional[float] = None,
    max_sample_step: float = _MAX_SAMPLE_STEP,
    step: Optional[float] = None,
    ik_attempts: int = _IK_ATTEMPTS,
    goal_configs: int = _GOAL_CONFIGS,
) -> Dict[str, Any]:
    """The checked options of :func:`plan_to` as the core's keywords (seed drawn if None)."""
    if seed is None:
        seed = secrets.randbits(63)
    return dict(
        time_limit=real_scalar("time_limit", time_limit, unit="s", ge=0.0),
        seed=integer("seed", seed, ge=0, le=2**64 - 1),
        goal_tolerance=real_scalar("goal_tolerance", goal_tolerance, unit="m", gt=0.0),
        orientation_tolerance=real_scalar("orientation_tolerance", orientation_tolerance, unit="rad", gt=0.0),
        margin=real_scalar("margin", margin, unit="m", ge=0.0),
        max_curvature_rate=real_scalar("max_curvature_rate", max_curvature_rate, unit="1/(m·s)", gt=0.0),
        max_tip_speed=None
        if max_tip_speed is None
        else real_scalar("max_tip_speed", max_tip_speed, unit="m/s", gt=0.0),
        dt=None if dt is None else real_scalar("dt", dt, unit="s", gt=0.0),
        max_sample_step=real_scalar("max_sample_step", max_sample_step, unit="m", gt=0.0),
        step=None if step is None else real_scalar("step", step, unit="m", gt=0.0),
        ik_attempts=integer("ik_attempts", ik_attempts, ge=1),
        goal_configs=integer("goal_configs", goal_configs, ge=1),
    )


def plan_to(
    robot: Any,
    q0: Any,
    goal: Any,
    *,
    obstacles: Sequence[Obstacle] = (),
    time_limit: float = _TIME_LIMIT,
    seed: Optional[int] = None,
    goal_tolerance: float = GOAL_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
    margin: float = _MARGIN,
    max_curvature_rate: float = MAX_CURVATURE_RATE,
    max_tip_speed: Optional[float] = None,
    dt: Optional[float] = None,
    max_sample_step: float = _MAX_SAMPLE_STEP,
    step: Optional[float] = None,
    ik_attempts: int = _IK_ATTEMPTS,
    goal_configs: int = _GOAL_CONFIGS,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
) -> Plan:
    """Plans a collision-free motion of ``robot`` from ``q0`` to ``goal``.

    Args:
        robot: a :class:`tdcr.Robot`. A paper-convention robot is planned on its torsion-free
            twin (the same segments; the same backbone, clearance and limits for ψ_i = φ_1 + … +
            φ_i, ERRATA E17) and the plan converted back (``q``, ``waypoints`` and the paper
            law's ``tendon_lengths``; ``tip_orientation_error`` is that of the twin's
            parallel-transported tip frame). Its tip frame rolls by ψ_m relative to the
            twin's, so a pose goal is refused, and so is a robot with stroke ranges (the
            paper's tendon law differs from the twin's), both naming the argument.
        q0: the start (2m,) in ``coordinates``; the motion starts there (bit for bit in
            curvature coordinates; in kappa_phi to rounding, κ ≥ 0 and φ normalised).
        goal: a tip position (3,) m, a tip pose (4, 4) (rigid transform, base frame), or a
            configuration (2m,) in ``coordinates``.
        obstacles: :class:`tdcr.Sphere`, :class:`tdcr.Capsule`, :class:`tdcr.Box`.
        time_limit: wall-time budget (s, ≥ 0) of the goal IK, the search and the shortcuts;
            the call returns shortly after it.
        seed: of the search (an int ≥ 0); None draws one, recorded in ``Plan.seed``. The
            same seed gives the identical plan (when the search ends within ``time_limit``).
        goal_tolerance: largest tip distance from the goal at the end (m, > 0; 1 mm).
        orientation_tolerance: largest tip orientation error at the end for a pose goal
            (rad, > 0; 0.5°).
        margin: clearance (m, ≥ 0) every configuration the search visits keeps; the edges
            between them are proven to keep a positive clearance.
        max_curvature_rate: largest |κ̇| of any segment (1/(m·s), > 0, finite).
        max_tip_speed: largest tip speed (m/s, > 0) or None.
        dt: sampling interval (s, > 0); None (default): the largest with which no backbone
            point moves more than ``max_sample_step`` between samples (by the certificate's
            displacement bound). A given dt keeps that spacing too: an edge that would move
            farther in one dt is traversed more slowly (more samples), never faster.
        max_sample_step: the largest motion (m, > 0; 2 mm) of any backbone point between two
            samples, by the certificate's bound, whatever ``dt``.
        step: largest extension of the search (m of backbone displacement bound, > 0);
            None: the robot's length.
        ik_attempts: IK solves tried for a tip goal (≥ 1).
        goal_configs: distinct collision-free goal configurations kept (≥ 1).
        coordinates: of ``q0``, a configuration ``goal`` and the returned ``Plan.q``.

    Returns:
        A frozen :class:`tdcr.Plan` with ``method="rrt_connect"``. ``success`` is True only if
        every sample keeps a positive exact clearance and every curvature, bend and stroke
        limit, every edge was certified (a positive clearance and every stroke range proven
        along the whole straight edge, not only at samples), and the last sample reaches the
        goal. ``clearance_bound`` is the certified lower bound on the clearance over the whole
        continuous motion (the least bound the edge certificates proved; +inf without
        obstacles) and ``clearance_bound_time`` the start of the edge where it is least;
        ``worst_clearance`` the least sample clearance; the ``worst_tip_*`` fields the goal
        errors where the motion ends. Otherwise
        ``reason`` says why: ``"start in collision: …"``, ``"start beyond the limits: …"``,
        ``"goal unreachable: the best IK solution came within … mm …"``, ``"goal inside an
        obstacle: …"``, ``"no path found within time_limit = … s …"``. A failed query
        returns the single sample q0. ``tip_position_error`` is the distance of the tip
        from the goal's tip position at each sample and ``target`` that position repeated;
        ``tip_orientation_error`` the angle from the goal orientation (pose and
        configuration goals, NaN for a position goal).

    Bad input (shapes, NaN, negative values, unknown options) raises TypeError or ValueError
    naming the argument.
    """
    if coordinates not in ("kappa_phi", "curvature"):
        raise ValueError(f"coordinates: unknown value {coordinates!r}, expected 'kappa_phi' or 'curvature'")
    if not isinstance(robot, _core.Robot):
        raise TypeError(f"robot: expected a tdcr.Robot, got {type(robot).__name__}")
    q0 = real_array("q0", q0)
    if q0.shape != (robot.n_config,):
        raise ValueError(f"q0: expected shape ({robot.n_config},), got {q0.shape}")
    if not np.all(np.isfinite(q0)):
        raise ValueError("q0: must be finite")
    core = _core_robot(robot)
    qc = np.ascontiguousarray(_core_q(robot, q0, coordinates), dtype=np.float64)
    g = _goal_array(robot, goal, coordinates)
    kw = _options(
        time_limit=time_limit,
        seed=seed,
        goal_tolerance=goal_tolerance,
        orientation_tolerance=orientation_tolerance,
        margin=margin,
        max_curvature_rate=max_curvature_rate,
        max_tip_speed=max_tip_speed,
        dt=dt,
        max_sample_step=max_sample_step,
        step=step,
        ik_attempts=ik_attempts,
        goal_configs=goal_configs,
    )
    obstacles = _obstacles(obstacles)
    obs = [_obstacle_tuple(i, o) for i, o in enumerate(obstacles)]
    start = time.perf_counter()
    d = _core._plan_to(core, qc, g, obs, kw)
    run_time = time.perf_counter() - start
    return _plan_of(d, robot, obstacles, coordinates, kw, run_time)


def _user_rows(robot: Any, q: np.ndarray, coordinates: str) -> np.ndarray:
    """The core's (T, 2m) curvature vectors in the user's robot and ``coordinates``."""
    if not len(q):
        return q
    return _user_q(q, robot.convention == "paper", "curvature", coordinates)


def _plan_of(d: dict, robot: Any, obstacles: tuple, coordinates: str, kw: dict, run_time: float) -> Plan:
    t_len = len(d["t"])
    q = _user_rows(robot, d["q"], coordinates)
    lengths = d["tendon_lengths"]
    if robot.convention == "paper":
        # the paper law's lengths (relative φ) of the user's robot
        lengths = np.asarray(robot.tendon_lengths(q, coordinates=coordinates)).reshape(t_len, -1)
    return Plan(
        t=_readonly(d["t"]),
        q=_readonly(q),
        tendon_lengths=_readonly(lengths),
        tip_position_error=_readonly(d["tip_position_error"]),
        tip_orientation_error=_readonly(d["tip_orientation_error"]),
        clearance=_readonly(d["clearance"]),
        alphas=_readonly(np.zeros((t_len, 0))),
        collided=bool(np.any(d["clearance"] < 0.0)),
        clipped=_readonly(d["beyond_limits"]),
        clip_count=int(np.count_nonzero(d["beyond_limits"])),
        substeps=_readonly(np.zeros(t_len, dtype=np.int64)),
        rate_limited=_readonly(np.zeros(t_len, dtype=bool)),
        **_whole_motion(d),
        success=bool(d["success"]),
        reason=str(d["reason"]),
        tracking_tolerance=kw["goal_tolerance"],
        orientation_tolerance=kw["orientation_tolerance"],
        method="rrt_connect",
        target=_readonly(np.tile(d["goal_position"], (t_len, 1))),
        robot=robot,
        obstacles=obstacles,
        points=(),
        coordinates=coordinates,
        hold_orientation=False,
        run_time=run_time,
        planning_time=float(d["planning_time"]),
        waypoints=_readonly(_user_rows(robot, d["waypoints"], coordinates)),
        state_checks=int(d["state_checks"]),
        motion_checks=int(d["motion_checks"]),
        seed=int(d["seed"]),
    )


def _whole_motion(d: Dict[str, Any]) -> Dict[str, float]:
    """The Plan's whole-motion fields, as the core computed them: the goal errors where the
    motion ends (a goal plan is judged by where it ends), the least exact sample clearance,
    and ``clearance_bound``, the certified lower bound on the clearance over the whole
    continuous motion (the least bound the edge certificates proved; +inf without obstacles,
    NaN without a planned motion) at the start time of its edge."""
    keys = ("worst_clearance", "worst_clearance_time", "clearance_bound", "clearance_bound_time")
    out = {k: float(d[k]) for k in keys}
    for k in ("worst_tip_position_error", "worst_tip_orientation_error"):
        out[k] = float(d[k])
        out[k + "_time"] = float(d["worst_tip_error_time"])
    return out


def plan_to_many(
    robot: Any,
    q0s: Any,
    goals: Sequence[Any],
    *,
    obstacles: Sequence[Obstacle] = (),
    seed: Optional[int] = None,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
    **options: Any,
) -> List[Plan]:
    """Plans N queries of one robot among the same obstacles in parallel (Rust, rayon, GIL
    released): query i from ``q0s[i]`` ((N, 2m) in ``coordinates``) to ``goals[i]`` (each a
    goal of :func:`plan_to`), with the seed ``seed + i``. Plan i equals
    ``plan_to(robot, q0s[i], goals[i], seed=seed + i, ...)`` bit for bit when both end within
    ``time_limit`` (each query has it for itself). ``options`` are those of :func:`plan_to`
    (an unknown one is a TypeError); ``run_time`` of each plan is the whole batch's."""
    if coordinates not in ("kappa_phi", "curvature"):
        raise ValueError(f"coordinates: unknown value {coordinates!r}, expected 'kappa_phi' or 'curvature'")
    if not isinstance(robot, _core.Robot):
        raise TypeError(f"robot: expected a tdcr.Robot, got {type(robot).__name__}")
    q = real_array("q0s", q0s)
    if q.ndim != 2 or q.shape[1] != robot.n_config:
        raise ValueError(f"q0s: expected shape (N, {robot.n_config}), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError("q0s: must be finite")
    core = _core_robot(robot)
    qc = np.ascontiguousarray(_core_q(robot, q, coordinates), dtype=np.float64)
    if isinstance(goals, np.ndarray) or not isinstance(goals, (list, tuple)):
        raise TypeError("goals: expected a list or tuple of goals, one per row of q0s")
    if len(goals) != len(q):
        raise ValueError(f"goals: expected {len(q)} goals, one per row of q0s, got {len(goals)}")
    gs = [_goal_array(robot, g, coordinates) for g in goals]
    kw = _options(seed=seed, **options)
    obstacles = _obstacles(obstacles)
    obs = [_obstacle_tuple(i, o) for i, o in enumerate(obstacles)]
    start = time.perf_counter()
    ds = _core._plan_to_batch(core, qc, gs, obs, kw)
    run_time = time.perf_counter() - start
    plans = []
    for i, d in enumerate(ds):
        kw_i = dict(kw, seed=(kw["seed"] + i) % 2**64)
        plans.append(_plan_of(d, robot, obstacles, coordinates, kw_i, run_time))
    return plans
