"""Type stubs of the compiled core ``tdcr._core`` (import from ``tdcr``). Units are SI."""

from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, TypeVar, Union

import numpy as np
import numpy.typing as npt
from typing_extensions import Self, disjoint_base, final

__all__ = [
    "ALPHA_MAX",
    "APPROACH_SPEED",
    "DAMPER_INFLUENCE",
    "DAMPER_SAFETY",
    "DAMPING",
    "DEFAULT_TOLERANCE",
    "GAIN",
    "GOAL_CONFIGS",
    "GOAL_IK_ATTEMPTS",
    "GOAL_MARGIN",
    "GOAL_MAX_SAMPLE_STEP",
    "GOAL_TIME_LIMIT",
    "GOAL_TOLERANCE",
    "INFLUENCE",
    "MARGIN",
    "MAX_CURVATURE_RATE",
    "MAX_TOTAL_STEPS",
    "ORIENTATION_TOLERANCE",
    "REPULSION_SPEED",
    "TRACKING_TOLERANCE",
    "InfeasibleError",
    "Robot",
    "Segment",
    "ShapeError",
    "SingularError",
    "TdcrError",
    "_GoalChecks",
    "_from_torsion_free",
    "_ik_solve",
    "_manipulability",
    "_moment_over_stiffness",
    "_native_loop",
    "_plan_dcm",
    "_plan_to",
    "_plan_to_batch",
    "_polyline_clearance",
    "_scenario",
    "_statics",
    "_to_torsion_free",
    "_workspace_sample",
    "build_info",
    "dcm_step",
    "to_curvature",
    "to_kappa_phi",
]

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Coordinates = Literal["kappa_phi", "curvature"]
Convention = Literal["torsion_free", "paper"]
Kind = Literal["hybrid", "spatial", "body"]
Reference = Literal["base", "segment"]
"""Which length a tendon length means. "base" (the default everywhere): from the robot's base
disk to the tendon's termination disk, what a motor, IK, the planner and MuJoCo see;
"segment": inside the tendon's own segment only (the paper's q_{i−1})."""
_R = TypeVar("_R", bound="Robot")

ALPHA_MAX: float
"""Default ``alpha_max`` of ``tdcr.plan_dcm``: the largest α of ``alphas="auto"``."""
APPROACH_SPEED: float
"""Default ``approach_speed`` ξ of ``tdcr.plan_dcm`` (m/s), ``method="qp"``."""
DAMPER_INFLUENCE: float
"""Default ``damper_influence`` d_i of ``tdcr.plan_dcm`` (m), ``method="qp"``."""
DAMPER_SAFETY: float
"""Default ``damper_safety`` d_s of ``tdcr.plan_dcm`` (m), ``method="qp"``."""
DAMPING: float
"""Default ``damping`` of ``tdcr.plan_dcm``: d of the DCM pseudo-inverses, √λ of the QP."""
DEFAULT_TOLERANCE: float
"""Default relative tolerance (of the segment length) of ``configuration``: 1e-6."""
GAIN: float
"""Default closed-loop ``gain`` K of ``tdcr.plan_dcm`` (1/s)."""
GOAL_CONFIGS: int
"""Default ``goal_configs`` of ``tdcr.plan_to``: distinct valid goal configurations kept."""
GOAL_IK_ATTEMPTS: int
"""Default ``ik_attempts`` of ``tdcr.plan_to``: IK solves tried for a tip goal."""
GOAL_MARGIN: float
"""Default ``margin`` of ``tdcr.plan_to`` (m): the clearance every valid state keeps."""
GOAL_MAX_SAMPLE_STEP: float
"""Default ``max_sample_step`` of ``tdcr.plan_to`` (m): the largest backbone motion between samples."""
GOAL_TIME_LIMIT: float
"""Default ``time_limit`` of ``tdcr.plan_to`` (s)."""
GOAL_TOLERANCE: float
"""Default ``goal_tolerance`` of ``tdcr.plan_to`` (m)."""
INFLUENCE: float
"""Default ``influence`` of ``tdcr.plan_dcm`` (m), the DCM methods."""
MARGIN: float
"""Default ``margin`` of ``tdcr.plan_dcm`` (m), the DCM methods."""
MAX_CURVATURE_RATE: float
"""Default ``max_curvature_rate`` of ``tdcr.plan_dcm`` (1/(m·s))."""
ORIENTATION_TOLERANCE: float
"""Default ``orientation_tolerance`` of ``tdcr.plan_dcm`` (rad): 0.5°."""
REPULSION_SPEED: float
"""Default ``repulsion_speed`` of ``tdcr.plan_dcm`` (m/s), the DCM methods."""
TRACKING_TOLERANCE: float
"""Default ``tracking_tolerance`` of ``tdcr.plan_dcm`` (m)."""

MAX_TOTAL_STEPS: int
"""Largest total work ``(1 + restarts) * max_iterations`` of one inverse-kinematics solve, in
trial steps (10⁹); larger counts are refused (a TdcrError naming the argument)."""

class TdcrError(ValueError):
    """An input tdcr refuses; the message starts with the argument at fault ("q: ...") and
    ``.arg`` names it. A ValueError, so ``except ValueError`` catches it too. Wrongly typed
    arguments are a TypeError instead."""

    arg: str | None
    """The name of the argument at fault ("q", "lengths" ...), or None when no single
    argument is (a result too large to allocate)."""

class ShapeError(TdcrError):
    """An array argument of the wrong shape; the message names it and the expected shape."""

class InfeasibleError(TdcrError):
    """Tendon lengths that no configuration of the inextensible robot produces."""

class SingularError(TdcrError):
    """A linear system that is singular at this configuration (e.g. a straight arm with
    ``damping=0``): use ``damping > 0`` or move off the singularity."""

@final
class Segment:
    """One constant-curvature segment of a tendon-driven continuum robot (SI units).

    ``length`` ℓ (m, inextensible) and ``tendon_radius`` R (m) are positive;
    ``tendon_angles`` are n ≥ 3 finite hole angles β_j in rad, no two at the same angle
    mod 2π (from x about z; default the paper's eq (18) placement 3π/2, 5π/6, π/6). Any turn
    is accepted, as in offset + 2πj/n: the model uses β_j mod 2π and ``tendon_angles`` keeps
    the values given. A pattern that can only be degrees is refused (use ``np.deg2rad``): an
    angle above 4π in magnitude, or every angle a whole multiple of 5 with the largest above
    2π. ``disks``
    spacer disks switch the tendon law to straight chords (ERRATA E7); ``radius`` (m) is the
    outer radius for collision checks, at least ``tendon_radius`` (the disks hold the holes);
    ``max_curvature`` (1/m) bounds |κ| for IK, ``workspace`` and the planner; ``stroke``
    (lo, hi) in m bounds the change of each of its tendons' base-referenced length from the
    straight robot; ``max_bend`` (rad, 0 < max_bend ≤ 2π, default π) bounds the bend angle
    |κℓ| for IK, ``workspace`` and the planner, so that no segment curls beyond a half turn.
    """

    def __new__(
        cls,
        length: float,
        tendon_radius: float,
        tendon_angles: Optional[ArrayLike] = None,
        disks: Optional[int] = None,
        radius: Optional[float] = None,
        max_curvature: Optional[float] = None,
        stroke: Optional[Tuple[float, float]] = None,
        max_bend: Optional[float] = None,
    ) -> Self: ...
    # the same parameters as __new__, for the docs: griffe reads a class's parameters from
    # __init__ (scripts/stubtest-allowlist.txt)
    def __init__(
        self,
        length: float,
        tendon_radius: float,
        tendon_angles: Optional[ArrayLike] = None,
        disks: Optional[int] = None,
        radius: Optional[float] = None,
        max_curvature: Optional[float] = None,
        stroke: Optional[Tuple[float, float]] = None,
        max_bend: Optional[float] = None,
    ) -> None: ...
    @property
    def length(self) -> float:
        """Backbone arc length ℓ (m)."""
    @property
    def tendon_radius(self) -> float:
        """Tendon hole radius R (m)."""
    @property
    def tendon_angles(self) -> Tuple[float, ...]:
        """Hole angles β_j (rad)."""
    @property
    def disks(self) -> Optional[int]:
        """Number of spacer disks, or None for continuous arcs."""
    @property
    def radius(self) -> Optional[float]:
        """Outer radius (m) for collision checks, or None."""
    @property
    def max_curvature(self) -> Optional[float]:
        """Largest |κ| (1/m) IK, workspace and the planner may command, or None."""
    @property
    def max_bend(self) -> float:
        """Largest bend angle |κℓ| (rad) IK, workspace and the planner may command (default π)."""
    def curvature_limit(self) -> float:
        """The segment's curvature limit (1/m): min(max_curvature, max_bend / length). The
        tendons' physical κR < 1 comes on top (``IkResult.curvature_limits`` lists the limits
        applied)."""
    @property
    def stroke(self) -> Optional[Tuple[float, float]]:
        """Stroke range (lo, hi) in m of this segment's tendons (change of the base-referenced
        length from the straight robot), or None."""
    @property
    def n_tendons(self) -> int:
        """Number of tendons ending in this segment."""

@disjoint_base
class Robot:
    """An m-segment tendon-driven continuum robot with piecewise constant curvature.

    Immutable; every method takes q explicitly: q = [κ1, φ1, κ2, φ2, …] (1/m, rad) or, with
    ``coordinates="curvature"``, [κx1, κy1, …] (1/m). A leading axis is a batch (GIL
    released, rayon), identical to a loop of single calls.
    """

    def __new__(cls, segments: Sequence[Segment], convention: Convention = "torsion_free") -> Self: ...
    @classmethod
    def uniform(
        cls: type[_R],
        n_segments: int,
        length: float,
        tendon_radius: float,
        *,
        convention: Convention = "torsion_free",
        tendon_angles: Optional[ArrayLike] = None,
        disks: Optional[int] = None,
        radius: Optional[float] = None,
        max_curvature: Optional[float] = None,
        stroke: Optional[Tuple[float, float]] = None,
        max_bend: Optional[float] = None,
    ) -> _R:
        """A robot of ``n_segments`` identical segments (arguments as for Segment)."""
    @property
    def segments(self) -> Tuple[Segment, ...]:
        """The segments, base first."""
    @property
    def n_segments(self) -> int:
        """Number of segments m."""
    @property
    def n_config(self) -> int:
        """Length of q: 2m."""
    @property
    def n_tendons(self) -> int:
        """Total number of tendons; segment 1's come first."""
    @property
    def convention(self) -> Convention:
        """Frame convention: "torsion_free" or "paper" (ERRATA E17)."""
    @property
    def total_length(self) -> float:
        """Sum of the segment lengths (m)."""
    def forward(self, q: ArrayLike, *, coordinates: Coordinates = "kappa_phi", out: Optional[Array] = None) -> Array:
        """Frames Σ0 … Σm, shape (m+1, 4, 4) (or (N, m+1, 4, 4)); translations in m (eq 16).
        ``out``: a writeable C-contiguous float64 array of that shape, written and returned
        (no allocation; its contents are unspecified after an error)."""
    def backbone(
        self, q: ArrayLike, points_per_segment: Optional[int] = None, *, coordinates: Coordinates = "kappa_phi"
    ) -> Array:
        """Backbone points (m·points_per_segment + 1, 3) in m, base first."""
    def _clearance(
        self, q: ArrayLike, obstacles: List[tuple], *, coordinates: Coordinates = "kappa_phi"
    ) -> Dict[str, Array]:
        """Private: exact whole-backbone clearance (m) from obstacle tuples, a dict of
        clearance, arc_length (m) and segment, each (n_obstacles,) or (N, n_obstacles)."""
    def frame_at(self, q: ArrayLike, s: float, *, coordinates: Coordinates = "kappa_phi") -> Array:
        """The (4, 4) frame at arc length ``s`` (m) from the base."""
    def disk_frames(
        self,
        q: ArrayLike,
        disks_per_segment: Optional[int] = None,
        *,
        coordinates: Coordinates = "kappa_phi",
    ) -> Array:
        """Frames (1 + Σn_i, 4, 4) of the discrete disk chain (torsion-free robots only)."""
    def jacobian(
        self,
        q: ArrayLike,
        point: Optional[int] = None,
        *,
        s: Optional[float] = None,
        kind: Kind = "hybrid",
        coordinates: Coordinates = "kappa_phi",
        out: Optional[Array] = None,
    ) -> Array:
        """(6, 2m) Jacobian (or (N, 6, 2m)), rows [v; ω] (m/s, rad/s per unit rate of q), of
        frame ``point`` (default the tip) or of the frame at arc length ``s``. ``out``: as for
        :meth:`forward`."""
    def tendon_lengths(
        self, q: ArrayLike, reference: Reference = "base", *, coordinates: Coordinates = "kappa_phi"
    ) -> Array:
        """Tendon lengths (n_tendons,) in m: from the base disk through every proximal segment
        (``reference="base"``, the default: what a motor or MuJoCo sees) or inside their own
        segment (``"segment"``)."""
    def tendon_length_jacobian(
        self, q: ArrayLike, reference: Reference = "base", *, coordinates: Coordinates = "kappa_phi"
    ) -> Array:
        """∂(tendon lengths)/∂q, (n_tendons, 2m) (ERRATA E19)."""
    def configuration(
        self,
        lengths: ArrayLike,
        reference: Reference = "base",
        *,
        coordinates: Coordinates = "kappa_phi",
        tolerance: float = ...,
    ) -> Array:
        """The configuration (2m,) producing tendon ``lengths`` (m, base-referenced by
        default). InfeasibleError (a ValueError) naming ``lengths`` when no configuration of the
        inextensible robot produces them, with a hint when another reading fits: the other
        ``reference``, displacements instead of lengths (use
        ``Robot.configuration_from_displacements``), or disk-chord lengths on a
        continuous-arc segment (use ``Segment(disks=n)`` or a looser ``tolerance``)."""
    def actuation_jacobian(
        self,
        lengths: ArrayLike,
        reference: Reference = "base",
        *,
        coordinates: Coordinates = "kappa_phi",
        tolerance: float = ...,
    ) -> Array:
        """∂q/∂(tendon lengths), (2m, n_tendons): eq (50)–(51) corrected (ERRATA E13)."""
    def tendon_jacobian(
        self,
        lengths: ArrayLike,
        point: Optional[int] = None,
        *,
        s: Optional[float] = None,
        kind: Kind = "hybrid",
        reference: Reference = "base",
        tolerance: float = ...,
    ) -> Array:
        """(6, n_tendons) map from tendon velocities (m/s) to the twist of a point (eq 53, 55)."""

def to_curvature(q: ArrayLike) -> Array:
    """[κ1, φ1, …] → [κx1, κy1, …] (1/m); shape (2m,) or (N, 2m)."""

def to_kappa_phi(q: ArrayLike) -> Array:
    """[κx1, κy1, …] → [κ1, φ1, …] with κ ≥ 0 and φ = 0 at κ = 0."""

def build_info() -> Dict[str, str]:
    """How this extension was built and what it runs on: ``"profile"`` ("release" or "debug"),
    ``"simd"`` (the instruction set the batch kernels chose at run time on this CPU: "x86-v4",
    "x86-v3" or "scalar") and ``"target"`` (architecture and OS it was compiled for)."""

def _to_torsion_free(q: ArrayLike, convention: str) -> List[float]:
    """[κ1, φ1, …] in ``convention`` → torsion-free [κ1, ψ1, …] (paper: ψ_i = φ_1 + … + φ_i)."""

def _from_torsion_free(q: ArrayLike, convention: str) -> List[float]:
    """Torsion-free [κ1, ψ1, …] → [κ1, φ1, …] in ``convention``; angles wrapped to (−π, π],
    φ = 0 for a straight segment."""

def _moment_over_stiffness(robot: Robot, tensions: ArrayLike, bending_stiffness: ArrayLike) -> List[float]:
    """κ = M/EI per segment in the robot's convention, [κ1, φ1, …] (1/m, rad); tensions (N) one
    per tendon, bending_stiffness EI (N·m²) one per segment (≤ 0: straight)."""

def _native_loop(robot: Robot, op: str, q: ArrayLike, n: int) -> float:
    """Benchmark support, not API: runs ``op`` ("forward", "jacobian", "jacobian_spatial",
    "tendon_lengths", "dcm") n times in the core at q; returns a checksum."""

# Private IK / workspace entry points (public API: tdcr.ik, tdcr.workspace, tdcr.manipulability).

def _ik_solve(
    robot: Robot,
    target: ArrayLike,
    q0: Optional[ArrayLike] = None,
    *,
    task: Literal["position", "pose"] = "position",
    tol: float = 1e-6,
    max_iterations: Optional[int] = None,
    restarts: Optional[int] = None,
    seed: Optional[int] = None,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
) -> Dict[str, Any]:
    """IK of target (3,) / (4, 4) or a batch (N, 3) / (N, 4, 4): a dict with keys q,
    tendon_lengths, converged, iterations, position_error, orientation_error (the fields of
    tdcr.ik.IkResult)."""

def _workspace_sample(robot: Robot, samples: int, seed: Optional[int] = None) -> Dict[str, Array]:
    """Seeded workspace samples: q (N, 2m), points (N, 3), orientations (N, 3, 3),
    manipulability (N,), condition (N,)."""

def _manipulability(
    robot: Robot,
    q: ArrayLike,
    kind: Literal["position", "hybrid"] = "position",
    *,
    coordinates: Literal["kappa_phi", "curvature"] = "kappa_phi",
) -> Array:
    """[Yoshikawa measure, condition number] of the tip Jacobian (curvature coordinates),
    shape (2,) or (N, 2)."""

# ---- planner (src/python/dcm.rs); typed wrappers in tdcr.planning and tdcr.scenarios -------

def dcm_step(
    robot: Robot,
    q: ArrayLike,
    tip_velocity: ArrayLike,
    *,
    points: Optional[Sequence[int]] = None,
    point_velocities: Optional[ArrayLike] = None,
    alphas: Optional[ArrayLike] = None,
    task: Literal["position", "pose"] = "position",
    damping: float = 0.0,
    method: Literal["paper", "task_priority"] = "paper",
    coordinates: Coordinates = "kappa_phi",
) -> Array:
    """One step of the dynamic coordination method (eq 56 corrected per ERRATA E15, E16,
    E18): q̇ (2m,) in the units of ``coordinates`` per second. ``damping`` defaults to the
    exact 0 (a rank-deficient J raises SingularError); :func:`tdcr.plan_dcm` damps by 1e-4."""

def _plan_dcm(
    robot: Robot,
    q0: ArrayLike,
    tip_path: ArrayLike,
    dt: float,
    obstacles: Sequence[tuple],
    method: Any,
    *,
    hold_orientation: bool,
    gain: float,
    coordinates: Coordinates,
    tracking_tolerance: float,
    orientation_tolerance: float,
    max_curvature_rate: float,
) -> Dict[str, Any]:
    """The planner's core (wrapped by tdcr.plan_dcm): ``method`` is a tdcr.PaperOptions,
    tdcr.TaskPriorityOptions or tdcr.QPOptions (the method's own options, for the DCM methods
    with the points and alphas), or a method's name for its default options; the keywords are
    the options every method shares. Returns a dict with t, q, tendon_lengths,
    tip_position_error, tip_orientation_error, clearance, alphas, collided, clipped,
    clip_count, substeps, rate_limited, success, reason."""

def _plan_to(
    robot: Robot,
    q0: ArrayLike,
    goal: ArrayLike,
    obstacles: Sequence[tuple],
    options: Dict[str, Any],
) -> Dict[str, Any]:
    """The core of tdcr.plan_to (which wraps it and checks its arguments): q0 and a
    configuration goal in curvature-vector coordinates, the options as one dict of the
    core's keywords (time_limit, seed, goal_tolerance, orientation_tolerance, margin,
    max_curvature_rate, max_tip_speed, dt, max_sample_step, step, ik_attempts,
    goal_configs; a key left out takes its default, an unknown one is a TypeError); returns
    a dict of arrays."""

def _plan_to_batch(
    robot: Robot,
    q0s: ArrayLike,
    goals: Sequence[ArrayLike],
    obstacles: Sequence[tuple],
    options: Dict[str, Any],
) -> List[Dict[str, Any]]:
    """The core of tdcr.plan_to_many: N starts (N, 2m) and a list of N goals, planned in
    parallel on rayon with the GIL released (seed + i for query i), the options as for
    _plan_to; returns a list of dicts."""

@final
class _GoalChecks:
    """tdcr's own state check and edge certificate of goal-directed planning, for driving
    another planner (e.g. OMPL) from Python through the same checks as ``tdcr.plan_to``.
    Configurations are in curvature-vector coordinates."""

    def __new__(cls, robot: Robot, obstacles: Sequence[tuple], margin: float) -> _GoalChecks: ...
    def state(self, q: ArrayLike) -> bool:
        """Whether q is within every limit and keeps more than the margin from every obstacle."""
    def motion(self, qa: ArrayLike, qb: ArrayLike) -> bool:
        """Whether the straight edge qa → qb (both valid states) is certified collision-free
        and within every stroke range."""
    def distance(self, qa: ArrayLike, qb: ArrayLike) -> float:
        """The certificate's bound on the largest backbone displacement from qa to qb (m)."""

def _scenario(name: Literal["fig4", "fig5", "fig6", "random"], seed: int = 0) -> Dict[str, Any]:
    """The geometry of a built-in scenario (wrapped by tdcr.scenarios): name, segments,
    convention, q0_curvature, tip_path, dt, obstacles, points, alphas, options."""

# Private statics entry point (public API: tdcr.statics.statics, Robot.statics).

def _statics(
    robot: Robot,
    tensions: ArrayLike,
    disks: Sequence[int],
    bending_stiffness: Union[float, ArrayLike],
    disk_mass: Union[float, ArrayLike],
    gravity: Optional[ArrayLike] = None,
    tip_force: Optional[ArrayLike] = None,
    tip_moment: Optional[ArrayLike] = None,
    q0: Optional[ArrayLike] = None,
    tolerance: float = 1e-10,
    max_iterations: int = 50,
    joints: Optional[Tuple[ArrayLike, Sequence[int]]] = None,
) -> Dict[str, Any]:
    """Static equilibrium of the disk chain (SI units): a dict with the fields of
    tdcr.statics.StaticsResult (disk_frames (K, 4, 4), q, fit_residual, tendon_lengths,
    tip_pose, converged, reason, iterations, residual, tolerance, min_stiffness_eigenvalue,
    tip_jacobian (6, n_tendons), continuation_steps, load_fraction, limit_points)."""

# Private clearance of polyline backbones (used by tdcr.mujoco.execute).

def _polyline_clearance(points: ArrayLike, radii: ArrayLike, obstacles: Sequence[tuple]) -> Dict[str, Array]:
    """Clearance (m) of T polylines of P points ((T, P, 3), m) with outer radius per piece
    ((P − 1,), m) from every obstacle (planner tuples): a dict with clearance (T, n_obstacles),
    piece (T, n_obstacles) the closest piece, point and normal (T, n_obstacles, 3)."""
