"""Read any MuJoCo tendon model as a tdcr robot: :func:`from_model` and :class:`MujocoModelMap`.

A model is read as a tendon-driven continuum robot when its backbone is a serial chain of bodies
carrying the sites of ``<spatial>`` tendons, e.g. tdcr's own :func:`tdcr.mjcf.to_mjcf` disk chain,
or rigid links with two or three hinges per link, one site per link for each tendon at the link's
mid-point, tendons from the base link to each segment's last site and motors with
``ctrl = −tension`` (the layout of several generators).

What is read, in the reference pose ``qpos0`` (which must be the straight robot):

* the **backbone axis** is the base body's z axis through its origin; every body of the chain
  carries, for each tendon through it, exactly one site, and these sites lie in one plane
  perpendicular to that axis: the body's **site plane** (a disk). Its frame, in any state, is the
  body frame carried to the plane's centre with the base plane's orientation at ``qpos0``;
* a **segment** ends at a site plane where tendons terminate; its length is the axial distance
  from the previous segment's last site plane (the base's for segment 1) to its own; its ``disks``
  is its number of site planes; the lengths add up to the robot's;
* each **tendon**'s hole radius and angle are those of its sites about the axis, measured from the
  base plane's x axis about its z axis; a tendon must keep its hole through every plane (the holes
  are shared), and the tendons of one segment must share one radius;
* **stiffness**: EI of a segment is the mean bending-joint stiffness (N·m/rad) times the plane
  spacing; a hinge along the backbone gives the torsion stiffness GJ the same way;
* **actuators** on the tendons: a motor pulls with ``tension = sign·ctrl``, ``sign = −gear·gain``
  (+1 for tdcr's own models, −1 for models with ``ctrl = −tension``); any actuator's pull on its
  tendon is ``−gear·actuator_force`` (``tdcr.mujoco._tensions``), and a tension outside a
  motor's ``ctrlrange`` is refused rather than clamped by MuJoCo.

Models that cannot be read so are refused with a ValueError that names what was found and why it
breaks the reading (a branching chain, sites not in planes, holes not shared, unequal hole radii
within a segment, a tendon that skips a body or wraps a geometry). Uneven plane spacing within a
segment is read, but flagged (``MujocoModelMap.uniform_spacing``): tdcr's disk law assumes
even spacing.

The steps of the reading live in ``tdcr.mujoco._import_chain`` (tendons, base, body chain)
and ``tdcr.mujoco._import_geometry`` (site planes, segments, plane frames, actuators); the
joints and stiffness in :mod:`~tdcr.mujoco.joint_model`. :class:`~tdcr.mujoco.MujocoChain` is
this map of tdcr's own model (:func:`tdcr.mjcf.to_mjcf`).

Units are SI: m, rad, N, N·m.
"""

from __future__ import annotations

import copy
import functools
import types
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from .._validate import integer, real_array, real_scalar
from . import _import_chain as chain_steps
from . import _import_geometry as geometry_steps
from ._qpos import BALL, qpos_from_q
from ._state import compare_state, measure_state, solve_tensions
from ._tensions import TRN_TENDON, tendon_pulls
from ._util import _readonly, import_mujoco
from .equilibrium import EquilibriumResult
from .joint_model import read_stiffness, refit_assumption
from .prediction import Prediction, predict_model
from .report import ComparisonReport
from .servo import solve_lengths

__all__ = ["MujocoModelMap", "from_model"]


@dataclass(frozen=True)
class MujocoModelMap:
    """How a MuJoCo tendon model reads as a tdcr robot (from :func:`from_model`).

    Indices are MuJoCo ids (``mj_name2id``) unless they say "tdcr"; tdcr tendons are ordered
    segment 1 first, each in MuJoCo tendon-id order, as in ``robot.tendon_lengths``.

    Attributes:
        robot: the inferred :class:`tdcr.Robot` (torsion-free convention; every segment has
            ``disks`` = its number of site planes, so its tendon law is the disk law, ERRATA E7).
        model: the ``mujoco.MjModel`` read.
        base_body: body id of the base (its site plane is the robot's base frame).
        tendon_ids: MuJoCo tendon id of each tdcr tendon.
        tendon_index: MuJoCo tendon id → tdcr tendon index (read-only mapping).
        disk_bodies: body id of each site plane, base first (1 + Σ disks,).
        disk_positions: arc length (m) of each site plane from the base plane (1 + Σ disks,).
        disk_sites: for each tdcr tendon, its site ids from the base plane to its end plane.
        segment_end_bodies: body id of each segment's last site plane.
        segment_end_disks: index into ``disk_bodies`` of each segment's last site plane.
        uniform_spacing: True if the site planes are evenly spaced within every segment (to the
            tolerance of :func:`from_model`); tdcr's disk law assumes it.
        spacing_message: what is uneven, or ``""``.
        actuator_ids: for each tdcr tendon, the id of the actuator on it, or −1.
        actuator_kinds: ``"motor"``, ``"position"``, ``"other"`` or ``"none"`` per tdcr tendon.
        actuator_signs: per tdcr tendon, ``tension = sign·ctrl`` for a motor (N per unit of
            ctrl), NaN otherwise.
        bending_stiffness: EI per segment (N·m²) from the joint stiffness; NaN if the segment has
            no bending joint.
        torsion_stiffness: GJ per segment (N·m²) from hinges along the backbone; for ball joints
            (isotropic stiffness) equal to EI; NaN if the segment has no torsion freedom.
        notes: findings that do not stop the reading (e.g. uneven joint stiffness).
        termination_sites: per tdcr tendon, the site ids after its last hole on the same body
            (a termination site, e.g. at the far end of the last link), or ``()``. The chords
            to them are rigid: MuJoCo's ``ten_length`` is tdcr's base-referenced length plus
            their constant length.

    Read-only properties, what the prediction, the servo solve and ``execute`` read of the
    model: ``plane_offsets`` (each site plane's frame in its body), ``bending_joints`` (the
    joints of each plane interval), ``termination_lengths`` (m), and at ``qpos0``
    ``base_frame`` (the base plane's world pose), ``joint_anchors`` and ``joint_axes`` (in the
    base plane's frame).
    """

    robot: Any
    model: Any = field(repr=False, compare=False)
    base_body: int
    tendon_ids: Tuple[int, ...]
    tendon_index: Mapping[int, int] = field(repr=False)
    disk_bodies: Tuple[int, ...]
    disk_positions: np.ndarray = field(repr=False)
    disk_sites: Tuple[Tuple[int, ...], ...] = field(repr=False)
    segment_end_bodies: Tuple[int, ...]
    segment_end_disks: Tuple[int, ...]
    uniform_spacing: bool
    spacing_message: str
    actuator_ids: Tuple[int, ...]
    actuator_kinds: Tuple[str, ...]
    actuator_signs: Tuple[float, ...]
    bending_stiffness: Tuple[float, ...]
    torsion_stiffness: Tuple[float, ...]
    notes: Tuple[str, ...]
    _offsets: np.ndarray = field(repr=False, compare=False)
    _joints: Tuple[Tuple[Tuple[int, ...], int, np.ndarray], ...] = field(repr=False, compare=False)
    termination_sites: Tuple[Tuple[int, ...], ...] = ()
    _length_offsets: Optional[np.ndarray] = field(default=None, repr=False, compare=False)

    # -- the read-only interface of the sibling modules (prediction, servo, execute) -------------
    @property
    def plane_offsets(self) -> np.ndarray:
        """Each site plane's frame in its body's frame (1 + Σ disks, 4, 4), read-only: the body
        frame carried to the plane's centre with the base plane's orientation at ``qpos0``."""
        return self._offsets

    @property
    def bending_joints(self) -> Tuple[Tuple[Tuple[int, ...], int, np.ndarray], ...]:
        """Per plane interval, the joints that bend it: (joint ids, ``mjtJoint`` type of the
        interval (ball or hinge), hinge axes (3, h) in the plane frame)."""
        return self._joints

    @property
    def termination_lengths(self) -> np.ndarray:
        """Per tdcr tendon, the constant length (m) of its chords through its termination sites:
        MuJoCo's ``ten_length`` minus tdcr's base-referenced length (read-only)."""
        if self._length_offsets is None:
            return _readonly(np.zeros(len(self.tendon_ids)))
        return self._length_offsets

    @functools.cached_property
    def _rest(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        mj = import_mujoco()
        d0 = mj.MjData(self.model)
        mj.mj_kinematics(self.model, d0)
        base = np.eye(4)
        base[:3, :3] = np.asarray(d0.xmat)[self.base_body].reshape(3, 3)
        base[:3, 3] = np.asarray(d0.xpos)[self.base_body]
        base = base @ self._offsets[0]
        r0, o0 = base[:3, :3], base[:3, 3]
        anchors = (np.asarray(d0.xanchor) - o0) @ r0
        axes = np.asarray(d0.xaxis) @ r0
        return _readonly(base), _readonly(anchors), _readonly(axes)

    @property
    def base_frame(self) -> np.ndarray:
        """World pose (4, 4) of the base plane at ``qpos0`` (read-only)."""
        return self._rest[0]

    @property
    def joint_anchors(self) -> np.ndarray:
        """Every joint's anchor (njnt, 3) in the base plane's frame at ``qpos0`` (m, read-only)."""
        return self._rest[1]

    @property
    def joint_axes(self) -> np.ndarray:
        """Every joint's axis (njnt, 3) in the base plane's frame at ``qpos0`` (read-only)."""
        return self._rest[2]

    # -- reading a state ------------------------------------------------------------------------
    def disk_frames(self, data: Any) -> np.ndarray:
        """Site-plane frames (1 + Σ disks, 4, 4) of an evaluated ``data`` (``xpos``/``xmat``
        current), in the base plane's frame."""
        b = np.asarray(self.disk_bodies)
        t = np.zeros((len(b), 4, 4))
        t[:, :3, :3] = np.asarray(data.xmat)[b].reshape(-1, 3, 3)
        t[:, :3, 3] = np.asarray(data.xpos)[b]
        t[:, 3, 3] = 1.0
        t = t @ self._offsets
        return np.linalg.inv(t[0]) @ t

    def tensions(self, data: Any) -> np.ndarray:
        """Tendon pulls (N, tdcr order) of an evaluated ``data``: −Σ gear·actuator_force over the
        actuators on each tendon (MuJoCo's tendon force is negative when it pulls)."""
        return tendon_pulls(self.model, data, self.tendon_index, len(self.tendon_ids))

    def ctrl_from_tensions(self, tensions: Sequence[float]) -> np.ndarray:
        """The ``ctrl`` of each tendon's motor (tdcr order) that pulls with ``tensions`` (N)."""
        u = self._check_tensions(tensions)
        return u / np.asarray(self.actuator_signs)

    def _check_tensions(self, tensions: Sequence[float]) -> np.ndarray:
        n = len(self.tendon_ids)
        u = real_array("tensions", tensions, "N").reshape(-1)
        if u.shape != (n,):
            raise ValueError(f"tensions: expected shape ({n},) (one per tendon, tdcr order), got {np.shape(tensions)}")
        if not np.all(np.isfinite(u)) or np.any(u < 0.0):
            raise ValueError(f"tensions: expected finite pulls ≥ 0 N, got {u.tolist()}")
        missing = [k for k, kind in enumerate(self.actuator_kinds) if kind != "motor"]
        if missing:
            k = missing[0]
            raise ValueError(
                f"tensions: tdcr tendon {k} (MuJoCo tendon {self.tendon_ids[k]}) has "
                f"no motor ({self.actuator_kinds[k]}), so no tension can be set"
            )
        for k, a in enumerate(self.actuator_ids):
            lo, hi = sorted(float(x) * self.actuator_signs[k] for x in self.model.actuator_ctrlrange[a])
            if bool(self.model.actuator_ctrllimited[a]) and not lo <= u[k] <= hi:
                raise ValueError(
                    f"tensions: tdcr tendon {k} (MuJoCo tendon {self.tendon_ids[k]}) can pull "
                    f"{lo:g}…{hi:g} N (its motor's ctrlrange, where MuJoCo clamps ctrl), got {u[k]:g} N"
                )
        return u

    def compare(
        self, data: Any, *, equilibrium: Optional[EquilibriumResult] = None, points_per_segment: int = 40
    ) -> ComparisonReport:
        """Compares tdcr with any MuJoCo state of this model: the user's simulation, a settled
        equilibrium (:meth:`solve`), a keyframe.

        ``data`` (a ``mujoco.MjData`` of ``model``) is not modified: a copy is evaluated
        (``mj_forward``). MuJoCo's tendon lengths, split per segment at the site planes, give
        (κ, φ) by the disk law (ERRATA E7), whose frames (``refit_*``) are compared with the site
        planes; the actuator forces give the tensions, from which tdcr predicts the shape
        (``predicted_*``, :meth:`predict`: the disk-chain statics where it models the model,
        else κ = M/EI, named in the report's ``prediction``). Frames are in the
        base plane's frame. ``equilibrium``: the result of :meth:`solve` for this state, carried
        into the report (its ``converged`` and ``reason``). Returns a :class:`ComparisonReport`
        in mode ``"state"``.
        """
        mj = import_mujoco()
        points_per_segment = integer("points_per_segment", points_per_segment, ge=1)
        if not isinstance(data, mj.MjData):
            raise TypeError(f"data: expected a mujoco.MjData, got {type(data).__name__}")
        if data.qpos.shape != (self.model.nq,):
            raise ValueError(f"data: has nq = {data.qpos.shape[0]}, the model {self.model.nq}")
        d = copy.copy(data)
        mj.mj_forward(self.model, d)
        meas = measure_state(self, d)
        if not np.all(np.isfinite(meas.frames)):
            raise ValueError("data: the MuJoCo state is not finite")
        pred = self.predict(meas.tensions, data=d)
        if equilibrium is not None:
            converged, reason = equilibrium.converged, equilibrium.reason
            solve_time = equilibrium.solve_time
        else:
            converged, reason, solve_time = True, "MuJoCo state compared as given", 0.0
        kinds = set(self.actuator_kinds)
        return compare_state(
            self,
            meas,
            robot=self.robot,
            mode="state",
            actuation="length" if kinds == {"position"} else "tension",
            inputs=meas.tensions,
            converged=converged,
            reason=reason,
            solve_time=solve_time,
            equilibrium=equilibrium,
            q_predicted=pred.q,
            prediction=pred.text,
            statics=pred.statics,
            points_per_segment=points_per_segment,
            refit_assumption=refit_assumption(self),
        )

    def predict(self, tensions: Any, *, data: Any = None) -> Prediction:
        """tdcr's prediction of this model's equilibrium under ``tensions`` (N, tdcr order):
        :func:`tdcr.statics.statics` of ``robot`` with the model's EI, site-plane masses and
        ``model.opt.gravity`` (in the base plane's frame) where statics can model the model
        (evenly spaced planes; between neighbouring planes one ball joint of stiffness EI/ds or
        only hinges, e.g. hinge pairs or triples, with their axes and stiffnesses, all halfway
        between the planes; masses at the plane centres and uniform per segment; no tendon
        springs); a wrench in ``data.xfrc_applied`` on the end disk's body (at the plane centre)
        is statics' tip force and moment, in the base plane's frame; otherwise (a wrench on
        another body, ``qfrc_applied``, …) the κ = M/EI fallback with the reason in its
        text (see :func:`tdcr.mujoco.prediction.external_statics_options`)."""
        return predict_model(self, tensions, data=data)

    # -- solving --------------------------------------------------------------------------------
    def qpos_from_q(self, q: npt.ArrayLike) -> np.ndarray:
        """A qpos that bends the chain as q (torsion-free [κ, φ] per segment): each
        plane-to-plane rotation δ = κ·Δs about (−sin φ, cos φ, 0) is given to the joints between
        the planes, exactly to one ball joint or three hinges with orthonormal axes (e.g. x, y,
        z), to first order to other hinges (e.g. a hinge pair). Other coordinates keep
        ``qpos0``. Used as the starting point of :meth:`solve`."""
        q = np.asarray(q, dtype=np.float64).reshape(-1)
        return qpos_from_q(self.model, q, self._joints, self.disk_positions, self.segment_end_disks)

    def solve(
        self,
        tensions: Optional[Sequence[float]] = None,
        *,
        lengths: Optional[Sequence[float]] = None,
        data: Any = None,
        qpos: Optional[npt.ArrayLike] = None,
        length_tolerance: float = 1e-4,
        **solver_options: Any,
    ) -> EquilibriumResult:
        """Static equilibrium of the model under tendon ``tensions`` (N, tdcr order; motors) or
        length targets ``lengths`` (m, tdcr order; position servos), with
        :func:`solve_equilibrium` (Newton's method, then a damped simulation if needed).

        ``tensions`` sets the motor controls of ``data`` (a new ``MjData`` if None) to
        :meth:`ctrl_from_tensions` and starts from ``qpos`` (default: :meth:`qpos_from_q` of
        tdcr's prediction, :meth:`predict`). ``lengths`` (every mapped tendon driven by a
        ``<position>`` servo) are MuJoCo's ``ten_length`` targets: each servo's ``ctrl`` is
        gear × target, the start is tdcr's disk-law configuration of the targets, and the
        result is converged only if every tendon ends within ``length_tolerance`` (m) of its
        target (a servo settles ``|force|/kp`` long, and an infeasible target leaves a tendon
        slack or overstretched). ``data`` is left at the result; pass it to :meth:`compare`
        (with ``equilibrium=`` the returned result). ``solver_options`` go to
        :func:`solve_equilibrium`.
        Wrenches set in ``data`` (``xfrc_applied``, ``qfrc_applied``) are part of the load: the
        equilibrium balances them, and the prediction (start and :meth:`compare`) takes a wrench
        on the end disk as statics' tip load.
        """
        mj = import_mujoco()
        if (tensions is None) == (lengths is None):
            raise ValueError("tensions, lengths: give exactly one of tensions or lengths=")
        if data is None:
            data = mj.MjData(self.model)
        elif not isinstance(data, mj.MjData):
            raise TypeError(f"data: expected a mujoco.MjData or None, got {type(data).__name__}")
        if tensions is None:
            return solve_lengths(self, lengths, data, qpos, length_tolerance, solver_options)[0]
        return solve_tensions(self, tensions, data, qpos, solver_options)[0]

    def execute(self, plan: Any, **options: Any) -> Any:
        """Runs ``plan`` (made on ``robot``) on this model with its own actuators: position
        servos get the planned tendon lengths, motors the feed-forward tensions of the planned
        shapes, in the map's tendon order and signs; the plan's obstacles are added as geoms to
        a copy of the model. Options: ``gravity`` (base frame, m/s²; None keeps the model's),
        ``settle``, ``timestep``, ``tracking_tolerance``, ``pretension``, ``progress`` as in
        :func:`tdcr.mujoco.execute`, and ``source`` (the model's MJCF text or ``MjSpec``;
        default MuJoCo's last loaded XML, checked against the model). Returns an
        :class:`~tdcr.mujoco.ExecutionReport` (see docs/execute.md). A model
        whose actuators cannot realise the plan is refused with a ValueError saying why."""
        from ._execute_map import execute_map

        return execute_map(self, plan, **options)


def from_model(
    model: Any, *, base_body: Any = None, tendons: Optional[Sequence[Any]] = None, tolerance: float = 1e-6
) -> MujocoModelMap:
    """Reads a compiled ``mujoco.MjModel`` as a tendon-driven continuum robot.

    See the module docstring of :mod:`tdcr.mujoco.model_map` for what is read and how.

    Args:
        model: a ``mujoco.MjModel`` whose backbone is a serial chain of bodies carrying the
            sites of spatial tendons, straight at ``qpos0``.
        base_body: the base body (id or name); default: the body of every tendon's first site.
        tendons: the tendons to read (ids or names); default: every spatial tendon.
        tolerance: how far (m) sites may be from their plane, holes from each other and radii
            within a segment from each other; also the tolerance of the even-spacing flag.

    Returns:
        A frozen :class:`MujocoModelMap`.

    Raises:
        ValueError: the model cannot be read as a TDCR; the message names what was found.
        TypeError: ``model`` is not a ``mujoco.MjModel``.
    """
    mj = import_mujoco()
    if not isinstance(model, mj.MjModel):
        raise TypeError(f"model: expected a compiled mujoco.MjModel, got {type(model).__name__}")
    tol = real_scalar("tolerance", tolerance, unit="m", gt=0.0)
    assert int(mj.mjtTrn.mjTRN_TENDON) == TRN_TENDON and int(mj.mjtJoint.mjJNT_BALL) == BALL
    r = chain_steps.Reader(mj, model, tol)
    tp = chain_steps.tendon_paths(r, tendons)
    base, chain = chain_steps.base_and_chain(r, tp, base_body)
    path = chain_steps.backbone_path(r, base, chain)
    data = mj.MjData(model)
    mj.mj_kinematics(model, data)
    planes = geometry_steps.site_planes(r, data, base, chain, tp)
    segs = geometry_steps.segments(r, tp, planes, chain)
    offsets = geometry_steps.plane_offsets(data, chain, planes)
    notes: list = []
    bend, tors, joints = read_stiffness(mj, model, path, chain, planes.s, segs.ends, offsets, notes, r.body)
    notes += geometry_steps.joint_notes(r, data, planes, segs.ends, joints)
    acts, kinds, signs = geometry_steps.actuators(r, segs.order, notes)
    order = segs.order
    uneven = "; ".join(segs.uneven)
    return MujocoModelMap(
        robot=segs.robot,
        model=model,
        base_body=int(base),
        tendon_ids=tuple(order),
        tendon_index=types.MappingProxyType({t: k for k, t in enumerate(order)}),
        disk_bodies=tuple(chain),
        disk_positions=_readonly(planes.s - planes.s[0]),
        disk_sites=tuple(tuple(tp.paths[t]) for t in order),
        segment_end_bodies=tuple(chain[e] for e in segs.ends),
        segment_end_disks=tuple(segs.ends),
        uniform_spacing=not uneven,
        spacing_message=(
            f"uneven site-plane spacing, which tdcr's disk law (even spacing ℓ/n) does not model: {uneven}"
            if uneven
            else ""
        ),
        actuator_ids=tuple(acts),
        actuator_kinds=tuple(kinds),
        actuator_signs=tuple(signs),
        bending_stiffness=tuple(bend),
        torsion_stiffness=tuple(tors),
        notes=tuple(notes),
        _offsets=_readonly(offsets),
        _joints=tuple((ids, kind, _readonly(axes)) for ids, kind, axes in joints),
        termination_sites=tuple(tuple(tp.terminations.get(t, ())) for t in order),
        _length_offsets=_readonly(geometry_steps.termination_lengths(data, tp, order)),
    )
