"""Motion planning: whole-arm avoidance with velocity dampers (``method="qp"``, the default)
and the paper's DCM (§IV, eq 56 corrected per ERRATA E15, E16, E18; ``method="paper"``).

The planning loop runs in the Rust core with the GIL released; this module converts the
obstacles and wraps the result in a frozen :class:`Plan`. Units are SI: m, s, rad.

Every plan is judged (in the core) over the whole integrated motion, at every sample and at
the end of every integration substep between them: ``Plan.success`` is True only if the tip
stays within ``tracking_tolerance`` of the path interpolated there (and
``orientation_tolerance`` of the held orientation), the whole backbone keeps a positive
clearance, certified between substeps by a bound on its speed, and no curvature or stroke
limit is reached; otherwise ``Plan.reason`` says what failed first, where and when.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Dict, Literal, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._twin import from_torsion_free, to_torsion_free
from ._twin import twin as torsion_free_twin
from ._validate import boolean, integer, real_array, real_scalar
from .obstacles import Box, Capsule, Obstacle, Sphere
from .plan_options import MethodOptions, PaperOptions, QPOptions, TaskPriorityOptions, refuse_foreign, resolve

__all__ = [
    "ALPHA_MAX",
    "APPROACH_SPEED",
    "DAMPER_INFLUENCE",
    "DAMPER_SAFETY",
    "DAMPING",
    "GAIN",
    "INFLUENCE",
    "MARGIN",
    "MAX_CURVATURE_RATE",
    "ORIENTATION_TOLERANCE",
    "REPULSION_SPEED",
    "TRACKING_TOLERANCE",
    "Plan",
    "dcm_step",
    "plan_dcm",
]

# The defaults of plan_dcm, each written once in the Rust core (src/plan/validate.rs,
# src/whole_arm.rs) and exported by it.
#: Default ``tracking_tolerance`` of :func:`plan_dcm` (m).
TRACKING_TOLERANCE: float = _core.TRACKING_TOLERANCE
#: Default ``orientation_tolerance`` of :func:`plan_dcm` (rad): 0.5°.
ORIENTATION_TOLERANCE: float = _core.ORIENTATION_TOLERANCE
#: Default ``max_curvature_rate`` of :func:`plan_dcm` (1/(m·s)).
MAX_CURVATURE_RATE: float = _core.MAX_CURVATURE_RATE
#: Default ``damping`` of :func:`plan_dcm` (d of the DCM, √λ of the QP); :func:`dcm_step`
#: defaults to 0 (see there).
DAMPING: float = _core.DAMPING
#: Default closed-loop ``gain`` K of :func:`plan_dcm` (1/s).
GAIN: float = _core.GAIN
#: Default ``margin`` of :func:`plan_dcm` (m; ``"paper"``, ``"task_priority"``).
MARGIN: float = _core.MARGIN
#: Default ``influence`` of :func:`plan_dcm` (m; ``"paper"``, ``"task_priority"``).
INFLUENCE: float = _core.INFLUENCE
#: Default ``repulsion_speed`` of :func:`plan_dcm` (m/s; ``"paper"``, ``"task_priority"``).
REPULSION_SPEED: float = _core.REPULSION_SPEED
#: Default ``alpha_max`` of :func:`plan_dcm` (``"paper"``, ``"task_priority"``).
ALPHA_MAX: float = _core.ALPHA_MAX
#: Default ``approach_speed`` ξ of :func:`plan_dcm` (m/s; ``"qp"``).
APPROACH_SPEED: float = _core.APPROACH_SPEED
#: Default ``damper_influence`` d_i of :func:`plan_dcm` (m; ``"qp"``).
DAMPER_INFLUENCE: float = _core.DAMPER_INFLUENCE
#: Default ``damper_safety`` d_s of :func:`plan_dcm` (m; ``"qp"``).
DAMPER_SAFETY: float = _core.DAMPER_SAFETY


#: One DCM step, eq (56) corrected (ERRATA E15, E16, E18): the compiled core's own function,
#: re-exported without a Python wrapper (a wrapper doubled the per-call cost); its signature
#: and types are in ``_core.pyi``, its docstring in ``src/python/dcm.rs``.
dcm_step = _core.dcm_step


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a)
    a.setflags(write=False)
    return a


def _obstacle_tuple(i: int, o: Any) -> tuple:
    if isinstance(o, Sphere):
        return ("sphere", o.center, o.radius)
    if isinstance(o, Capsule):
        return ("capsule", o.a, o.b, o.radius)
    if isinstance(o, Box):
        return ("box", o.center, o.half_extents, o.rotation)
    raise TypeError(f"obstacles[{i}]: expected tdcr.Sphere, tdcr.Capsule or tdcr.Box, got {type(o).__name__}")


#: The whole-motion fields of :class:`Plan` (floats), as the core returns them.
_WORST = (
    "worst_tip_position_error",
    "worst_tip_position_error_time",
    "worst_tip_orientation_error",
    "worst_tip_orientation_error_time",
    "worst_clearance",
    "worst_clearance_time",
    "clearance_bound",
    "clearance_bound_time",
)


@dataclass(frozen=True)
class Plan:
    """A planned motion. Every per-step array has T rows, sampled at ``t`` (s); arrays are
    read-only.

    The verdict covers the whole integrated motion, not only the samples: ``success`` is True
    only if at every sample and at the end of every integration substep between them the tip
    is within ``tracking_tolerance`` (m) of the path interpolated there and, when the
    orientation is a task, within ``orientation_tolerance`` (rad) of it, the whole backbone's
    clearance is positive (exact, on the arcs) and certified positive between substep ends by
    a bound on the backbone's speed, no curvature or stroke limit was reached (a saturation is
    not a success), and the integration stayed within its substep budget (256 substeps per
    interval on average, at least 65,536 per plan). ``reason`` says what failed first, where
    and when (e.g. ``"collision with obstacles[1] (Capsule) at t = 1.230 s, s = 0.310 m
    (segment 3), depth 4.20 mm"``, ``"tracking lost at t = 2.100 s: 3.400 mm > 1 mm"``, or,
    where the target is out of reach, ``"the path leaves the reachable workspace at t = 0.815
    s; the closest reachable point is 1.043 mm away at t = 0.960 s, …"``), or summarises a
    success.

    Fields: ``q`` (T, 2m) in ``coordinates``; ``tendon_lengths`` (T, n_tendons), base-referenced
    (m); ``tip_position_error`` (T,) m; ``tip_orientation_error`` (T,) rad (NaN where the
    orientation is free); ``clearance`` (T,) m, the minimum over obstacles and the whole
    backbone minus each segment's outer radius (+inf without obstacles); ``alphas`` (T, s) the
    scale factors used in the step starting at each sample (the last row: what the last sample
    would use); ``collided`` whether any clearance was negative; ``clipped`` (T, m) where a
    curvature or stroke limit saturated in the step reaching the sample, ``clip_count`` how
    often; ``substeps`` (T,) the integration substeps of the interval starting at each sample;
    ``rate_limited`` (T,) where q̇ was scaled down to ``max_curvature_rate``; ``target`` (T, 3)
    the tip path; ``method`` the planning method; ``run_time`` the planner's wall time (s).

    Over the whole motion (every substep end, not only the samples), with the time (s) at
    which each occurs: ``worst_tip_position_error`` (m) and ``worst_tip_position_error_time``;
    ``worst_tip_orientation_error`` (rad) and ``worst_tip_orientation_error_time`` (NaN for a
    position task); ``worst_clearance`` (m, exact) and ``worst_clearance_time``;
    ``clearance_bound`` (m), the certified lower bound of the clearance over the continuous
    motion, and ``clearance_bound_time`` (the start of the substep where it is least).
    Without obstacles the clearances are +inf and their times NaN.
    Goal-directed plans (:func:`tdcr.plan_to`) fill the fields of the search too:
    ``planning_time`` (s, the search's own time), ``waypoints`` (K, 2m) the collision-free
    configurations the search found before shortcutting (in ``coordinates``), ``state_checks``
    and ``motion_checks`` the exact clearance evaluations and edge certificates made, and
    ``seed``; for :func:`plan_dcm` they keep their defaults (NaN, None, 0, 0, None).
    """

    t: np.ndarray
    q: np.ndarray
    tendon_lengths: np.ndarray
    tip_position_error: np.ndarray
    tip_orientation_error: np.ndarray
    clearance: np.ndarray
    alphas: np.ndarray
    collided: bool
    clipped: np.ndarray
    clip_count: int
    substeps: np.ndarray
    rate_limited: np.ndarray
    worst_tip_position_error: float
    worst_tip_position_error_time: float
    worst_tip_orientation_error: float
    worst_tip_orientation_error_time: float
    worst_clearance: float
    worst_clearance_time: float
    clearance_bound: float
    clearance_bound_time: float
    success: bool
    reason: str
    tracking_tolerance: float
    orientation_tolerance: float
    method: str
    target: np.ndarray
    robot: Any
    obstacles: Tuple[Obstacle, ...]
    points: Tuple[int, ...]
    coordinates: str
    hold_orientation: bool
    run_time: float
    planning_time: float = float("nan")
    waypoints: Optional[np.ndarray] = None
    state_checks: int = 0
    motion_checks: int = 0
    seed: Optional[int] = None

    @property
    def max_tip_position_error(self) -> float:
        """Largest tip position error over the plan (m)."""
        return float(np.max(self.tip_position_error))

    @property
    def max_tip_orientation_error(self) -> float:
        """Largest tip orientation error (rad); NaN when the orientation was free."""
        e = self.tip_orientation_error
        return float(np.max(e)) if np.all(np.isfinite(e)) else float("nan")

    @property
    def min_clearance(self) -> float:
        """Smallest clearance over the plan (m); +inf without obstacles."""
        return float(np.min(self.clearance))

    def q_kappa_phi(self) -> np.ndarray:
        """``q`` as [κ1, φ1, …] whatever ``coordinates`` the plan was made in."""
        return self.q if self.coordinates == "kappa_phi" else _core.to_kappa_phi(self.q)

    def q_curvature(self) -> np.ndarray:
        """``q`` as the curvature vector [κx1, κy1, …]."""
        return self.q if self.coordinates == "curvature" else _core.to_curvature(self.q)


def _core_problem(
    robot: Any, q0: np.ndarray, coordinates: str, method: str, hold_orientation: bool, path: np.ndarray
) -> Tuple[Any, np.ndarray, Literal["kappa_phi", "curvature"]]:
    """The robot, q0 and coordinates the core plans with.

    A torsion-free robot is planned in curvature coordinates (singularity-free). The
    paper-convention frame is not differentiable in curvature coordinates at κ = 0 (ERRATA
    E17.2), so a paper-convention robot is planned in (κ, φ) by the DCM methods; ``"qp"``,
    whose law is written in curvature coordinates, plans the torsion-free robot with the same
    segments (the same backbone for φ_i = ψ_i − ψ_{i−1}, ERRATA E17), which holds for a
    position task without stroke limits (the paper frame rolls the tip, and the rolled disks
    route the tendons differently); otherwise it is refused, naming ``method``.
    """
    kappa_phi = q0 if coordinates == "kappa_phi" else _core.to_kappa_phi(q0)
    if robot.convention != "paper":
        return robot, _core.to_curvature(q0) if coordinates == "kappa_phi" else q0, "curvature"
    if method != "qp":
        return robot, kappa_phi, "kappa_phi"
    if hold_orientation or path.ndim == 3:
        raise ValueError(
            "method: 'qp' plans a paper-convention robot on its torsion-free twin, which holds "
            "for a position task only (the paper frame rolls the tip by ψ_m, ERRATA E17); use "
            "method='paper' or convention='torsion_free'"
        )
    if any(seg.stroke is not None for seg in robot.segments):
        raise ValueError(
            "method: 'qp' plans a paper-convention robot on its torsion-free twin, whose "
            "tendon strokes differ (the paper frame rolls the disks); use method='paper' or "
            "convention='torsion_free' with stroke limits"
        )
    x = _core.to_curvature(to_torsion_free(kappa_phi, "paper"))
    return torsion_free_twin(robot), np.asarray(x, dtype=np.float64), "curvature"


def _user_q(q: np.ndarray, twin: bool, core_coords: str, coordinates: str) -> np.ndarray:
    """The core's (T, 2m) q in the user's robot and ``coordinates``."""
    if twin:
        # the twin's curvature vectors → paper (κ, φ_rel); a straight segment adds no roll
        kp = q if core_coords == "kappa_phi" else _core.to_kappa_phi(q)
        q, core_coords = from_torsion_free(kp, "paper"), "kappa_phi"
    if core_coords == coordinates:
        return q
    return _core.to_kappa_phi(q) if coordinates == "kappa_phi" else _core.to_curvature(q)


def plan_dcm(
    robot: Any,
    q0: Any,
    tip_path: Any,
    *,
    dt: float,
    obstacles: Sequence[Obstacle] = (),
    points: Sequence[int] = (),
    alphas: Union[str, Any] = "auto",
    hold_orientation: bool = False,
    gain: float = GAIN,
    damping: float = DAMPING,
    margin: float = MARGIN,
    influence: float = INFLUENCE,
    repulsion_speed: float = REPULSION_SPEED,
    alpha_max: float = ALPHA_MAX,
    method: Union[Literal["qp", "paper", "task_priority"], MethodOptions] = "qp",
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
    approach_speed: float = APPROACH_SPEED,
    damper_influence: float = DAMPER_INFLUENCE,
    damper_safety: float = DAMPER_SAFETY,
    tracking_tolerance: float = TRACKING_TOLERANCE,
    orientation_tolerance: float = ORIENTATION_TOLERANCE,
    max_curvature_rate: float = MAX_CURVATURE_RATE,
) -> Plan:
    """Plans a closed-loop DCM motion of ``robot`` from ``q0`` along ``tip_path``.

    Args:
        robot: a :class:`tdcr.Robot`.
        q0: the start configuration (2m,) in ``coordinates``; bent, or use ``damping > 0``
            (a straight arm is singular, ERRATA S6).
        tip_path: (T, 3) tip positions (m) or (T, 4, 4) tip poses, sampled every ``dt`` (s).
            It must start at the tip of q0: a first sample farther than
            ``tracking_tolerance`` (or a first pose turned by more than
            ``orientation_tolerance``) is refused with a ValueError naming ``tip_path`` and
            the distance. Samples farther than 1e150 m from the base, or steps whose velocity
            Δp/dt overflows, are refused too.
        dt: the sampling interval of ``tip_path`` (s), > 0; the plan is recorded at these
            samples. It is not the integration step: each interval is integrated by RK4 in as
            many substeps as the motion needs (bend change ≤ 0.02 rad per substep, obstacle
            distances changing by ≤ a quarter of the clearance, at most 0.1/``gain`` s),
            bounds that do not depend on ``dt``, so a finer ``dt`` only samples the same
            motion more densely (between samples the path is interpolated linearly).
        obstacles: :class:`tdcr.Sphere`, :class:`tdcr.Capsule`, :class:`tdcr.Box`.
        points: frame indices k (1 … m−1) of the characteristic points (§IV step 2).
        alphas: ``"auto"`` (α_k grows with obstacle proximity, up to ``alpha_max``), an (s,)
            array of fixed scale factors, or a (T, s) schedule.
        hold_orientation: keep the tip orientation of q0 (a pose task), as in Figs 5–6. A
            bool (numpy bools too); anything else is a TypeError, not a truth test.
        gain: closed-loop gain K (1/s) on the tip error: ẋ = ẋ_d + K·e.
        damping: d ≥ 0 of every pseudo-inverse Jᵀ(JJᵀ + d²I)⁻¹ (ERRATA E15). The planner
            damps by default (``DAMPING`` = 1e-4) because its integration passes near
            singular configurations; :func:`dcm_step` defaults to the exact 0 for one step.
        margin: clearance (m) at which the repulsion has unit weight.
        influence: clearance (m) beyond which an obstacle does not act (> margin).
        repulsion_speed: the characteristic points' repulsive speed (m/s) at unit weight.
        alpha_max: largest α of ``alphas="auto"``.
        method: ``"qp"`` (the default): reactive whole-arm avoidance with hard clearance
            constraints; ``"paper"``: eq (56) with repulsive characteristic ``points``,
            exactly the paper's planner (its figures use it); ``"task_priority"``: the
            task-priority form of ERRATA E18, its stacked point task damped by
            max(damping, 0.1·‖J_s N‖_F) so that nearly infeasible point directions do not
            make the motion stiff (docs/planner.md). With ``"qp"`` At every integration stage q̇ solves
            min ½|J q̇ − ẋ|² + ½ damping²·|q̇|² subject to, for every segment and obstacle
            closer than ``damper_influence``, the velocity damper
            ḋ ≥ −ξ (d − d_s)/(d_i − d_s) on the closest point of the continuous backbone
            (ξ = ``approach_speed``, d_i = ``damper_influence``, d_s = ``damper_safety``),
            and dampers on the curvature and stroke limits (see docs/planner_qp.md).
            ``"qp"`` takes no ``points`` (a ValueError naming ``points`` says to pass
            ``method="paper"`` for them) and no ``alphas``; ``margin``, ``influence``,
            ``repulsion_speed`` and ``alpha_max`` act only on the other methods. It beats
            ``"paper"`` on the generated obstacle scenes of
            :func:`tdcr.scenarios.generate` (``benchmarks/planner.py``), hence the default.
        approach_speed: ξ (m/s), the approach speed the ``"qp"`` dampers allow at
            ``damper_influence``; > 0.
        damper_influence: d_i (m), the clearance below which an obstacle constrains the
            ``"qp"`` motion; > ``damper_safety``.
        damper_safety: d_s (m) ≥ 0, the clearance the ``"qp"`` dampers keep.
        coordinates: of ``q0`` and of the returned ``Plan.q``, in either convention. (The
            core plans a torsion-free robot in curvature coordinates, a paper-convention one
            in (κ, φ) for ``"paper"`` and ``"task_priority"``, since its frame is not
            differentiable in curvature coordinates at κ = 0 (ERRATA E17.2); ``"qp"`` plans a
            paper-convention robot on the torsion-free robot with the same segments and
            backbone, for a position task without stroke limits only: otherwise a
            ValueError naming ``method``.)
        tracking_tolerance: largest tip position error (m, > 0; default 1 mm) of a successful
            plan, at every sample.
        orientation_tolerance: largest tip orientation error (rad, > 0; default 0.5° =
            0.00873 rad) of a successful plan, when the orientation is a task.
        max_curvature_rate: largest curvature rate |κ̇| of any segment (1/(m·s), > 0;
            default 100, ``inf`` for none). A step asking for more is slowed down (direction
            kept) and flagged in ``Plan.rate_limited``; tracking then suffers and the verdict
            says so.

    The scalar options are real numbers (Python or numpy ints and floats, or 0-d arrays of
    them; not bools, strings, complex numbers or sequences), finite, and ≥ 0 (``dt`` > 0);
    violations raise TypeError or ValueError naming the option.

    Returns:
        A frozen :class:`Plan`.
    """
    if coordinates not in ("kappa_phi", "curvature"):
        raise _core.TdcrError(f"coordinates: unknown value {coordinates!r}, expected 'kappa_phi' or 'curvature'")
    if not isinstance(robot, _core.Robot):
        raise TypeError(f"robot: expected a tdcr.Robot, got {type(robot).__name__}")
    q0 = real_array("q0", q0)
    if q0.shape != (robot.n_config,):
        raise _core.ShapeError(f"q0: expected shape ({robot.n_config},), got {q0.shape}")
    if not np.all(np.isfinite(q0)):
        raise _core.TdcrError("q0: must be finite")
    path = real_array("tip_path", tip_path)
    dt = real_scalar("dt", dt, unit="s", gt=0.0)
    hold_orientation = boolean("hold_orientation", hold_orientation)
    gain = real_scalar("gain", gain, unit="1/s", ge=0.0)
    damping = real_scalar("damping", damping, ge=0.0)
    margin = real_scalar("margin", margin, unit="m", ge=0.0)
    influence = real_scalar("influence", influence, unit="m")
    if not influence > margin:
        raise ValueError(
            f"influence, margin: influence must exceed margin, got influence = {influence!r} m "
            f"and margin = {margin!r} m"
        )
    repulsion_speed = real_scalar("repulsion_speed", repulsion_speed, unit="m/s", ge=0.0)
    alpha_max = real_scalar("alpha_max", alpha_max, ge=0.0)
    approach_speed = real_scalar("approach_speed", approach_speed, unit="m/s", gt=0.0)
    damper_influence = real_scalar("damper_influence", damper_influence, unit="m", gt=0.0)
    damper_safety = real_scalar("damper_safety", damper_safety, unit="m", ge=0.0)
    if not damper_safety < damper_influence:
        raise ValueError(
            f"damper_safety, damper_influence: damper_safety must be below damper_influence, got "
            f"{damper_safety!r} m and {damper_influence!r} m"
        )
    tracking_tolerance = real_scalar("tracking_tolerance", tracking_tolerance, unit="m", gt=0.0)
    orientation_tolerance = real_scalar("orientation_tolerance", orientation_tolerance, unit="rad", gt=0.0)
    max_curvature_rate = real_scalar("max_curvature_rate", max_curvature_rate, unit="1/(m·s)", finite=False, gt=0.0)
    if isinstance(method, (PaperOptions, TaskPriorityOptions, QPOptions)):
        given = dict(
            points=points,
            alphas=alphas,
            damping=damping,
            margin=margin,
            influence=influence,
            repulsion_speed=repulsion_speed,
            alpha_max=alpha_max,
            approach_speed=approach_speed,
            damper_influence=damper_influence,
            damper_safety=damper_safety,
        )
        refuse_foreign(method.method, given)
        o = resolve(method, given)
        method_name = method.method
        points, alphas, damping = o["points"], o["alphas"], o["damping"]
        margin, influence, repulsion_speed, alpha_max = (
            o["margin"],
            o["influence"],
            o["repulsion_speed"],
            o["alpha_max"],
        )
        approach_speed, damper_influence, damper_safety = o["approach_speed"], o["damper_influence"], o["damper_safety"]
    elif not isinstance(method, str):
        raise TypeError(
            "method: expected a str ('paper', 'task_priority' or 'qp') or tdcr.PaperOptions, "
            f"tdcr.TaskPriorityOptions or tdcr.QPOptions, got {type(method).__name__}"
        )
    else:
        method_name = method
    try:
        obstacles = tuple(obstacles)
    except TypeError:
        raise TypeError("obstacles: expected a sequence of tdcr.Sphere, tdcr.Capsule or tdcr.Box") from None
    obs = [_obstacle_tuple(i, o) for i, o in enumerate(obstacles)]
    if isinstance(points, (str, bytes)) or not hasattr(points, "__iter__"):
        raise TypeError(f"points: expected a sequence of frame indices, got {type(points).__name__}")
    pts = tuple(integer(f"points[{i}]", p) for i, p in enumerate(points))
    if isinstance(alphas, str):
        if alphas != "auto":
            raise ValueError(f"alphas: expected 'auto' or an array, got {alphas!r}")
        al = None
    else:
        al = real_array("alphas", alphas)
    refuse_foreign(
        method_name,
        dict(
            points=pts,
            alphas=alphas,
            margin=margin,
            influence=influence,
            repulsion_speed=repulsion_speed,
            alpha_max=alpha_max,
            approach_speed=approach_speed,
            damper_influence=damper_influence,
            damper_safety=damper_safety,
        ),
    )
    core_robot, qc, core_coords = _core_problem(robot, q0, coordinates, method_name, hold_orientation, path)
    core_method: Union[str, MethodOptions]
    if isinstance(method, (PaperOptions, TaskPriorityOptions, QPOptions)):
        core_method = method
    elif method_name == "qp":
        core_method = QPOptions(damping, approach_speed, damper_influence, damper_safety)
    elif method_name in ("paper", "task_priority"):
        cls = PaperOptions if method_name == "paper" else TaskPriorityOptions
        given_alphas: Any = "auto" if al is None else al  # the class stores arrays as tuples
        core_method = cls(pts, given_alphas, damping, margin, influence, repulsion_speed, alpha_max)
    else:
        core_method = method_name  # the core refuses it, listing the methods
    start = time.perf_counter()
    d = _core._plan_dcm(
        core_robot,
        qc,
        path,
        dt,
        obs,
        core_method,
        hold_orientation=hold_orientation,
        gain=gain,
        coordinates=core_coords,
        tracking_tolerance=tracking_tolerance,
        orientation_tolerance=orientation_tolerance,
        max_curvature_rate=max_curvature_rate,
    )
    run_time = time.perf_counter() - start
    q = _user_q(d["q"], core_robot is not robot, core_coords, coordinates)
    if core_robot is not robot:
        # the twin's tendons are routed through torsion-free disks: the robot's own lengths
        d["tendon_lengths"] = np.asarray(robot.tendon_lengths(q, coordinates=coordinates), dtype=np.float64)
    worst: Dict[str, Any] = {name: float(d[name]) for name in _WORST}
    p = np.asarray(path, dtype=np.float64)
    target = p[:, :3, 3] if p.ndim == 3 else p
    return Plan(
        t=_readonly(d["t"]),
        q=_readonly(q),
        tendon_lengths=_readonly(d["tendon_lengths"]),
        tip_position_error=_readonly(d["tip_position_error"]),
        tip_orientation_error=_readonly(d["tip_orientation_error"]),
        clearance=_readonly(d["clearance"]),
        alphas=_readonly(d["alphas"]),
        collided=bool(d["collided"]),
        clipped=_readonly(d["clipped"]),
        clip_count=int(d["clip_count"]),
        substeps=_readonly(d["substeps"]),
        rate_limited=_readonly(d["rate_limited"]),
        **worst,
        success=bool(d["success"]),
        reason=str(d["reason"]),
        tracking_tolerance=tracking_tolerance,
        orientation_tolerance=orientation_tolerance,
        method=method_name,
        target=_readonly(np.array(target, copy=True)),
        robot=robot,
        obstacles=obstacles,
        points=tuple(pts),
        coordinates=coordinates,
        hold_orientation=hold_orientation,
        run_time=run_time,
    )
