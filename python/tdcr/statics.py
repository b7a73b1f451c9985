"""Statics of the disk chain under tendon pulls, gravity and a tip wrench (Rust core).

:func:`statics` solves the static equilibrium of exactly the model that
:func:`tdcr.mjcf.to_mjcf` writes for MuJoCo, with the same defaults and meaning of every option:

* per segment ``n`` disks at pitch ``ds = ℓ/n``, the base disk fixed at the origin;
* a ball joint halfway between neighbouring disks, isotropic stiffness ``EI/ds`` (bending and
  torsion alike, GJ = EI), so that the chain without load is the discrete constant-curvature
  chain of :meth:`tdcr.Robot.disk_frames` (ERRATA E7);
* every tendon a chain of straight chords between its holes ``(R cos β, R sin β, 0)`` on the
  base disk and every disk up to the end disk of its segment, with potential energy ``T·L``:
  it pushes on every hole where it changes direction and pulls its termination disk, as a
  MuJoCo spatial tendon through sites does;
* each moving disk's weight ``disk_mass · gravity`` at its origin;
* ``tip_force`` and ``tip_moment`` (base-frame components) at the end disk's origin, as
  MuJoCo's ``xfrc_applied`` of that body.

``joints=`` replaces the ball joints by hinges (hinge pairs, i.e. universal joints, or hinge
triples, any axes and stiffnesses; :func:`hinge_joints`), as MuJoCo models that join rigid
links with hinges have them.

The solver is Newton's method on the joint moments with an analytic Jacobian and a line
search, from the constant-curvature prediction κ = M/EI (or ``q0``). It stops when the largest
residual moment is below ``tolerance`` times the largest single moment on a joint. A result is
``converged`` only if it met that tolerance *and* the equilibrium is stable (the symmetrised
stiffness is positive definite).

Where that Newton solve fails (no convergence, or an unstable equilibrium), the load is
continued: tensions, gravity and the tip wrench are scaled together from 0 (the straight
chain) to 1 in adaptive steps, each warm-started from the last equilibrium by the tangent
predictor and accepted only at a stable equilibrium; where the stable branch ends at a limit
point of the load the chain snaps to the next stable one by the overdamped motion (as a
heavily damped simulation would). The result's ``continuation_steps``, ``load_fraction`` and
``limit_points`` report the path. Only when continuation fails too is the result
``converged=False``, its ``reason`` starting with "no stable equilibrium" and giving the load
fraction where the stable path ended. The ordinary case, where Newton from the start
converges, never runs the continuation. Hinge joints (``joints=``) get the same continuation,
after Newton from κ = M/EI and then from the straight chain have both failed.

Units are SI: m, N, N·m, kg, m/s², rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence, Union

import numpy as np
import numpy.typing as npt

from . import _core
from ._validate import integer, real_scalar

if TYPE_CHECKING:  # pragma: no cover
    from ._core import Robot

__all__ = ["StaticsResult", "hinge_joints", "statics"]

Vector3 = Union[Sequence[float], npt.NDArray[np.float64], None]


@dataclass(frozen=True, eq=False)
class StaticsResult:
    """The outcome of :func:`statics` (immutable; arrays are read-only).

    Attributes:
        disk_frames: (1 + Σn, 4, 4) frames of the base disk and of every disk, base frame
            (m). Physical frames: under load they may twist (the ball joints take torsion).
        q: (2m,) per segment the (κ, φ) (1/m, rad; robot's convention) whose discrete
            constant-curvature chain best fits the segment's disks (least squares on the disk
            origins, in the frame of the segment's base disk).
        fit_residual: (m,) the largest distance of a segment's disk from that fitted chain (m);
            0 without gravity and tip load.
        tendon_lengths: (n_tendons,) base-referenced tendon lengths (m): the sum of each
            tendon's chords from the base disk to its termination disk (MuJoCo's
            ``ten_length``).
        tip_pose: (4, 4) frame of the end disk (``disk_frames[-1]``).
        converged: the residual met the tolerance and the equilibrium is stable.
        reason: why it converged or not, in words.
        iterations: Newton iterations, all phases (from the start, then over the
            continuation's steps and snaps if it ran).
        residual: ‖g‖∞, the largest residual joint moment (N·m).
        tolerance: the threshold ``residual`` had to meet (N·m).
        min_stiffness_eigenvalue: smallest eigenvalue of the symmetrised stiffness ∂g/∂ω
            (N·m/rad) in the ball joints' coordinates (as MuJoCo's dofs); ≤ 0: unstable
            (buckling). With a tip moment (a load without potential, ∂g/∂ω not symmetric)
            where that test fails: the smallest real part of the eigenvalues of ∂g/∂ω itself
            (> 0: the overdamped motion returns to the equilibrium). NaN if the solve did
            not get that far.
        tip_jacobian: (6, n_tendons) d(tip position, tip rotation)/d(tensions) at the
            equilibrium, by the implicit function theorem (m/N and rad/N). Rows 0–2 are the
            tip origin, rows 3–5 the tip rotation as a base-frame rotation vector
            (δR_tip = [δθ]× R_tip). NaN unless converged.
        continuation_steps: load steps of the continuation in the load; 0 when Newton from
            the start (κ = M/EI or ``q0``) converged by itself.
        load_fraction: the largest fraction of the load (tensions, gravity and tip wrench
            scaled together) at which the path found a stable equilibrium: 1.0 when
            converged, below 1 where continuation stopped (``reason`` says why), NaN when
            continuation did not run.
        limit_points: limit points of the load crossed on the path (each a snap to another
            stable branch, followed as a heavily damped motion); 0: none.
    """

    disk_frames: npt.NDArray[np.float64]
    q: npt.NDArray[np.float64]
    fit_residual: npt.NDArray[np.float64]
    tendon_lengths: npt.NDArray[np.float64]
    tip_pose: npt.NDArray[np.float64]
    converged: bool
    reason: str
    iterations: int
    residual: float
    tolerance: float
    min_stiffness_eigenvalue: float
    tip_jacobian: npt.NDArray[np.float64]
    continuation_steps: int
    load_fraction: float
    limit_points: int

    def __post_init__(self) -> None:
        for name in _ARRAY_FIELDS:
            getattr(self, name).setflags(write=False)

    @classmethod
    def _from_core(cls, d: dict) -> StaticsResult:
        """The result from ``_core._statics``'s dict of every field (its arrays fresh and
        already read-only): the fields are set directly, without the dataclass ``__init__``
        and ``setflags`` (most of the Python-side cost of a 2 × 10 solve)."""
        out = object.__new__(cls)
        out.__dict__.update(d)
        return out


_ARRAY_FIELDS = ("disk_frames", "q", "fit_residual", "tendon_lengths", "tip_pose", "tip_jacobian")


def statics(
    robot: Robot,
    tensions: Any,
    *,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = 0.01,
    disk_mass: Union[float, Sequence[float]] = 1e-3,
    gravity: Vector3 = None,
    tip_force: Vector3 = None,
    tip_moment: Vector3 = None,
    q0: Any = None,
    tolerance: float = 1e-10,
    max_iterations: int = 50,
    joints: Any = None,
) -> StaticsResult:
    """Static equilibrium of the disk chain of ``robot`` (the model of :func:`tdcr.mjcf.to_mjcf`).

    Args:
        robot: a :class:`tdcr.Robot` (either convention; ``q`` and ``q0`` use it).
        tensions: (n_tendons,) tendon pulls (N, finite, ≥ 0), in ``robot.tendon_lengths`` order.
        disks_per_segment: int or one per segment; ``None``: each segment's ``disks``, else 10.
        bending_stiffness: EI per segment (N·m², > 0; scalar or one per segment).
        disk_mass: mass of each moving disk per segment (kg, ≥ 0; scalar or one per segment).
        gravity: (3,) gravitational acceleration in the base frame (m/s²), any direction;
            ``None``: none. (``to_mjcf(gravity=True)`` is ``(0, 0, -9.81)``.)
        tip_force: (3,) force on the end disk at its origin (N, base frame); ``None``: none.
        tip_moment: (3,) moment on the end disk (N·m, base frame); ``None``: none.
        q0: (2m,) start configuration (robot's convention, kappa_phi); ``None``: κ = M/EI.
        tolerance: relative tolerance on the residual joint moments (> 0).
        max_iterations: Newton iterations allowed from the start (≥ 1); a continuation in
            the load, if needed, gets 4 × as many over all its steps (at most 8 per step).
        joints: ``None``: the ball joints above. Otherwise the joints as hinges, as MuJoCo
            models with hinge pairs (universal joints) or hinge triples join their links: one
            entry per moving disk (Σn, base side first), each an (h, 4) array of rows
            ``(axis_x, axis_y, axis_z, stiffness)`` (stiffness in N·m/rad, ≥ 0), the hinges
            in MuJoCo's order for one body: each axis in the disk frame as the hinges before
            it turned it, all at the joint's anchor halfway between the disks, spring
            reference 0; ``h = 0`` is a rigid joint. The hinge stiffnesses replace
            ``bending_stiffness``, which then only sets the start (κ = M/EI).
            ``min_stiffness_eigenvalue`` is then in the hinge angles. See
            :func:`hinge_joints` for uniform universal joints and hinge triples.

    Returns:
        A frozen :class:`StaticsResult`.

    Raises:
        TypeError: naming the argument, for a non-real or boolean input.
        ValueError: naming the argument, for wrong shapes, NaN/inf, negative tensions,
            non-positive stiffness or negative masses.
    """
    # plain int / float arguments in range skip the Python checks; a float tolerance goes to
    # the Rust core as it is, which checks it (finite and > 0) with the same message
    if type(disks_per_segment) is int and disks_per_segment >= 1:
        counts = [disks_per_segment] * robot.n_segments
    else:
        from .mjcf import disk_counts  # here: tdcr.mujoco imports this module

        counts = disk_counts(robot, disks_per_segment)  # as to_mjcf counts them
    if type(tolerance) is not float:
        tolerance = real_scalar("tolerance", tolerance, gt=0.0)
    if not (type(max_iterations) is int and max_iterations >= 1):
        max_iterations = integer("max_iterations", max_iterations, ge=1)
    packed = None if joints is None else _pack_joints(joints, sum(counts))
    d = _core._statics(
        robot,
        tensions,
        counts,
        bending_stiffness,
        disk_mass,
        gravity,
        tip_force,
        tip_moment,
        q0,
        tolerance,
        max_iterations,
        packed,
    )
    return StaticsResult._from_core(d)


def _pack_joints(joints: Any, n: int) -> tuple:
    """``joints`` (n entries of (h, 4) rows) as one (H, 4) float array and the rows per joint."""
    from ._validate import real_array

    if isinstance(joints, (str, bytes)) or not hasattr(joints, "__len__"):
        raise TypeError(f"joints: expected a sequence of {n} (h, 4) arrays, got {type(joints).__name__}")
    if len(joints) != n:
        raise ValueError(f"joints: expected {n} entries (one per moving disk), got {len(joints)}")
    rows, counts = [], []
    for j, entry in enumerate(joints):
        a = np.asarray(real_array(f"joints[{j}]", entry), dtype=np.float64)
        if a.size == 0:
            counts.append(0)
            continue
        if a.ndim != 2 or a.shape[1] != 4:
            raise ValueError(f"joints[{j}]: expected shape (h, 4) (axis x, y, z, stiffness), got {a.shape}")
        rows.append(a)
        counts.append(a.shape[0])
    flat = np.ascontiguousarray(np.vstack(rows)) if rows else np.zeros((0, 4))
    return flat, counts


def hinge_joints(
    robot: Robot,
    kind: str = "universal",
    *,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = 0.01,
    torsion_stiffness: Union[float, Sequence[float], None] = None,
) -> list:
    """Uniform hinge joints for :func:`statics`'s ``joints``: per segment, every joint a
    hinge about x then one about y (``kind="universal"``, a hinge pair) or x, y, z
    (``kind="triple"``, with ``torsion_stiffness`` GJ), of stiffness EI/ds (GJ/ds for z),
    ds = ℓ/n. Stiffnesses in N·m², per segment or one for all."""
    from .mjcf import disk_counts

    if kind not in ("universal", "triple"):
        raise ValueError(f"kind: expected 'universal' or 'triple', got {kind!r}")
    counts = disk_counts(robot, disks_per_segment)
    m = robot.n_segments
    ei = np.broadcast_to(np.asarray(bending_stiffness, dtype=np.float64), (m,))
    if kind == "triple":
        if torsion_stiffness is None:
            raise ValueError("torsion_stiffness: a hinge triple needs GJ (N·m²)")
        gj = np.broadcast_to(np.asarray(torsion_stiffness, dtype=np.float64), (m,))
    out = []
    for i, seg in enumerate(robot.segments):
        ds = seg.length / counts[i]
        rows = [[1.0, 0.0, 0.0, ei[i] / ds], [0.0, 1.0, 0.0, ei[i] / ds]]
        if kind == "triple":
            rows.append([0.0, 0.0, 1.0, gj[i] / ds])
        out.extend([np.array(rows)] * counts[i])
    return out
