"""A MuJoCo disk chain of a tdcr robot: :class:`MujocoChain` and :func:`compare`.

The chain is tdcr's own MJCF (:func:`tdcr.mjcf.to_mjcf`) read back by :func:`from_model`: its
``model_map`` does the reading, qpos, prediction, solving and comparison, and the chain adds
what it knows of the model it wrote: the exact robot (its convention, its own tendon laws, the
exact lengths and stiffnesses), the solve by tension or length with the last equilibrium as a
warm start, and the comparison of a given q.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .._validate import boolean, integer, real_array, real_scalar
from ._qpos import BALL
from ._state import compare_state, measure_state, solve_tensions
from ._util import _from_physical, _readonly, _to_physical, import_mujoco
from .equilibrium import EquilibriumResult, _replace, _static_residual
from .mjcf import DEFAULT_BENDING_STIFFNESS, _gravity, _per_segment, disk_counts, to_mjcf
from .model_map import MujocoModelMap, from_model
from .prediction import Prediction, predict_model
from .report import ComparisonReport
from .servo import solve_lengths

__all__ = ["MujocoChain", "compare"]


class MujocoChain:
    """A compiled MuJoCo disk-chain model of a robot, for repeated comparisons.

    Building it writes the MJCF (:func:`tdcr.mjcf.to_mjcf`), compiles it once and reads it back
    with :func:`from_model`; each :meth:`compare` or :meth:`solve` then reuses the model and
    warm-starts from the last equilibrium when that is closer than the constant-curvature
    prediction.

    Args:
        robot: a :class:`tdcr.Robot` (either convention).
        disks_per_segment: int or one per segment; ``None``: each segment's ``disks`` or 10.
        bending_stiffness: EI per segment (N·m²).
        actuation: ``"tension"`` or ``"length"`` (see :func:`tdcr.mjcf.to_mjcf`).
        gravity: ``True`` adds gravity along −z; a 3-vector (m/s²) sets it.
        **mjcf_options: further keyword arguments of :func:`tdcr.mjcf.to_mjcf`.

    Its attributes are the arguments as given or resolved (``robot``, ``actuation``,
    ``disks_per_segment``, ``bending_stiffness``), the MuJoCo model built from them (``xml``,
    ``model``, ``data``) and ``model_map``, the :class:`MujocoModelMap` of that model with the
    exact torsion-free robot, EI and disk positions it was written from.
    """

    def __init__(
        self,
        robot: Any,
        disks_per_segment: Union[int, Sequence[int], None] = None,
        bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
        actuation: str = "tension",
        gravity: Union[bool, Sequence[float]] = False,
        **mjcf_options: Any,
    ) -> None:
        mj = import_mujoco()
        self._mj = mj
        self.robot = robot
        self.actuation = actuation
        self.gravity = tuple(_gravity(gravity))
        counts = disk_counts(robot, disks_per_segment)
        self.disks_per_segment: Tuple[int, ...] = tuple(counts)
        self.bending_stiffness: Tuple[float, ...] = tuple(
            _per_segment("bending_stiffness", bending_stiffness, robot.n_segments, allow_zero=True)
        )
        self.xml = to_mjcf(
            robot,
            disks_per_segment=list(counts),
            bending_stiffness=list(self.bending_stiffness),
            actuation=actuation,
            gravity=gravity,
            **mjcf_options,
        )
        self.model = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(self.model)
        phys = _physical_robot(robot, counts)
        self.model_map = _exact_map(from_model(self.model), phys, self.bending_stiffness)
        self._last_qpos: Optional[np.ndarray] = None
        self._last_prediction: Optional[Prediction] = None

    # -- configuration ↔ qpos -----------------------------------------------------------------
    def qpos_from_q(self, q: npt.ArrayLike) -> np.ndarray:
        """MuJoCo qpos of the chain bent as q (robot's convention): a unit quaternion per ball
        joint, or the angles (a, b, c) of the hinge triple with Rx(a)·Ry(b)·Rz(c) the bend."""
        return self.model_map.qpos_from_q(_to_physical(np.asarray(q, dtype=np.float64), self.robot.convention))

    # -- prediction ---------------------------------------------------------------------------
    def predict(self, tensions: Any) -> Prediction:
        """tdcr's prediction of this chain's equilibrium under ``tensions`` ((n_tendons,) N,
        finite; a negative one falls back): :func:`tdcr.statics.statics` with everything MuJoCo
        is given (the disk counts, EI, the hinge triples of ``torsion_stiffness`` with their
        stiffnesses read from the compiled model, the disk masses read from it,
        ``model.opt.gravity`` as it is now), or the κ = M/EI fallback, with the reason in its
        text, where statics cannot model the chain (disk masses varying within a segment under
        gravity, EI = 0, applied wrenches other than one on the end disk) or did not converge. A
        wrench in ``self.data.xfrc_applied`` on the end disk's body (world frame, at its origin)
        is statics' ``tip_force`` and ``tip_moment``, as :func:`solve_equilibrium` balances it.
        This is :meth:`tdcr.mujoco.MujocoModelMap.predict` of ``model_map``, made for ``robot``."""
        return predict_model(self.model_map, tensions, data=self.data, robot=self.robot)

    # -- public -------------------------------------------------------------------------------
    def solve(
        self,
        *,
        tensions: Optional[Sequence[float]] = None,
        lengths: Optional[Sequence[float]] = None,
        warm_start: bool = True,
        length_tolerance: float = 1e-4,
        **solver_options: Any,
    ) -> Tuple[EquilibriumResult, np.ndarray]:
        """Sets the controls and solves the static equilibrium.

        Give exactly one of ``tensions`` (N, pull ≥ 0, ``actuation="tension"``) or ``lengths``
        (m, base-referenced targets, ``actuation="length"``), each (n_tendons,) in
        ``robot.tendon_lengths`` order. Returns (result, q_predicted in the robot's convention):
        for tensions :meth:`predict`'s q, from which MuJoCo's Newton solve starts; for lengths
        (no tensions to predict from) tdcr's disk-law configuration of the targets, as before.
        ``solver_options`` go to :func:`solve_equilibrium`. With ``lengths``, a result is
        converged only if every tendon ends within ``length_tolerance`` (m) of its target: a
        servo settles ``|force|/kp`` long, and an infeasible target leaves a tendon slack or
        overstretched.
        """
        if (tensions is None) == (lengths is None):
            raise ValueError("tensions, lengths: give exactly one of tensions= or lengths=")
        warm_start = boolean("warm_start", warm_start)
        length_tolerance = real_scalar("length_tolerance", length_tolerance, unit="m", gt=0.0)
        mp, data = self.model_map, self.data
        picked = [0.0]

        def pick(q_start: np.ndarray) -> np.ndarray:
            # start from whichever of the prediction and the last equilibrium is closer
            t = time.perf_counter()
            last = self._last_qpos if warm_start else None
            if last is not None and self._residual(last) < self._residual(q_start):
                q_start = last
            picked[0] = time.perf_counter() - t
            return q_start

        options = self._solver_defaults(solver_options)
        pred = None
        if tensions is not None:
            u = self._check_pulls(tensions)
            result, pred = solve_tensions(mp, u, data, None, options, robot=self.robot, pick=pick)
            assert pred is not None
            q_pred = _from_physical(_to_physical(pred.q, self.robot.convention), self.robot.convention)
        else:
            if self.actuation != "length":
                raise ValueError("lengths= needs a chain built with actuation='length'")
            result, q_phys = solve_lengths(mp, lengths, data, None, length_tolerance, options, pick=pick)
            assert q_phys is not None
            q_pred = _from_physical(q_phys, self.robot.convention)
        result = _replace(result, solve_time=result.solve_time + picked[0])
        if result.converged:
            self._last_qpos = np.array(result.qpos)
        self._last_prediction = pred
        return result, np.asarray(q_pred, dtype=np.float64)

    def _residual(self, qpos: np.ndarray) -> float:
        return _static_residual(self._mj, self.model, self.data, qpos)

    def _check_pulls(self, tensions: Any) -> np.ndarray:
        """``tensions`` as pulls within the motors' range [0, max_tension] (ValueError naming it)."""
        if self.actuation != "tension":
            raise ValueError("tensions= needs a chain built with actuation='tension'")
        nt = self.model.ntendon
        u = real_array("tensions", tensions, "N").reshape(-1)
        if u.shape != (nt,):
            raise ValueError(f"tensions: expected shape ({nt},), got {np.shape(tensions)}")
        hi = self.model.actuator_ctrlrange[:, 1]
        if not np.all(np.isfinite(u)) or np.any(u < 0.0) or np.any(u > hi):
            raise ValueError(
                f"tensions: expected finite pulls in [0, {hi.max():g}] N (tendons only pull; "
                f"raise max_tension to go higher), got {u.tolist()}"
            )
        return u

    def _solver_defaults(self, solver_options: Dict[str, Any]) -> Dict[str, Any]:
        applied = bool(np.any(np.asarray(self.data.xfrc_applied)) or np.any(np.asarray(self.data.qfrc_applied)))
        hinges = any(kind != BALL for _, kind, _ in self.model_map.bending_joints)
        if hinges and not any(self.gravity) and not applied:
            # tdcr's hinge-triple chain: each chord spans one disk's joints, so the coloured
            # Jacobian is exact, as for ball joints
            return {"jacobian": "coloured", **solver_options}
        return dict(solver_options)

    def compare(
        self,
        *,
        tensions: Optional[Sequence[float]] = None,
        lengths: Optional[Sequence[float]] = None,
        q: Optional[Sequence[float]] = None,
        warm_start: bool = True,
        points_per_segment: int = 40,
        **solver_options: Any,
    ) -> ComparisonReport:
        """Runs MuJoCo for one input and compares it with tdcr. Give exactly one of
        ``tensions``, ``lengths`` (see :meth:`solve`) or ``q`` (robot's convention; the MuJoCo
        joints are set from it, no equilibrium is solved). Returns a :class:`ComparisonReport`.
        """
        given = [x is not None for x in (tensions, lengths, q)]
        if sum(given) != 1:
            raise ValueError("tensions, lengths, q: give exactly one of tensions=, lengths= or q=")
        points_per_segment = integer("points_per_segment", points_per_segment, ge=1)
        mj, model, data = self._mj, self.model, self.data
        m = self.robot.n_segments
        eq: Optional[EquilibriumResult] = None
        if q is not None:
            qin = real_array("q", q).reshape(-1)
            if qin.shape != (2 * m,):
                raise ValueError(f"q: expected shape ({2 * m},), got {np.shape(q)}")
            if not np.all(np.isfinite(qin)):
                raise ValueError("q: must be finite")
            data.qpos[:] = self.qpos_from_q(qin)
            data.ctrl[:] = 0.0
            mode, inputs, converged, solve_time, q_pred = "q", qin, True, 0.0, qin
            reason = "MuJoCo joints set from q (kinematic comparison, no equilibrium solved)"
        else:
            eq, q_pred = self.solve(tensions=tensions, lengths=lengths, warm_start=warm_start, **solver_options)
            mode = "tensions" if tensions is not None else "lengths"
            inputs = np.asarray(tensions if tensions is not None else lengths, dtype=np.float64)
            converged, reason, solve_time = eq.converged, eq.reason, eq.solve_time
            data.qpos[:] = eq.qpos
        data.qvel[:] = 0.0
        mj.mj_forward(model, data)
        meas = measure_state(self.model_map, data)
        statics = None
        if mode == "q":
            meas = dataclasses.replace(meas, tensions=np.full(model.ntendon, np.nan))
            prediction = "the input q"
        elif mode == "tensions" and self._last_prediction is not None:  # set by solve()
            prediction, statics = self._last_prediction.text, self._last_prediction.statics
        else:
            prediction = "disk law of the length targets"
        return compare_state(
            self.model_map,
            meas,
            robot=self.robot,
            mode=mode,
            actuation=self.actuation,
            inputs=np.asarray(inputs, dtype=np.float64),
            converged=converged,
            reason=reason,
            solve_time=solve_time,
            equilibrium=eq,
            q_predicted=q_pred,
            prediction=prediction,
            points_per_segment=points_per_segment,
            statics=statics,
        )


def _physical_robot(robot: Any, counts: Sequence[int]) -> Any:
    """The torsion-free twin of ``robot`` with ``counts`` disks: the chain to_mjcf writes."""
    import tdcr

    return tdcr.Robot(
        [
            tdcr.Segment(
                s.length,
                s.tendon_radius,
                tendon_angles=list(s.tendon_angles),
                disks=counts[i],
                radius=s.radius,
                max_curvature=s.max_curvature,
            )
            for i, s in enumerate(robot.segments)
        ],
        convention="torsion_free",
    )


def _exact_map(mp: MujocoModelMap, phys: Any, bending_stiffness: Sequence[float]) -> MujocoModelMap:
    """The map read from tdcr's own MJCF with the exact values it was written from: the robot,
    EI and the disk positions (the read ones differ by rounding only, which is checked)."""
    counts = [s.disks for s in phys.segments]
    why = _differs(mp.robot, phys)
    s_all, acc = [0.0], 0.0
    for i, seg in enumerate(phys.segments):
        s_all.extend(acc + seg.length / counts[i] * np.arange(1, counts[i] + 1))
        acc += seg.length
    if why is None and np.max(np.abs(np.asarray(mp.disk_positions) - s_all)) > 1e-9 * max(acc, 1.0):
        why = "disk positions differ"
    if why is not None:  # pragma: no cover - to_mjcf and from_model disagree: a bug in tdcr
        raise RuntimeError(f"tdcr's MJCF of the robot reads back as a different robot: {why}")
    return dataclasses.replace(
        mp, robot=phys, bending_stiffness=tuple(float(x) for x in bending_stiffness), disk_positions=_readonly(s_all)
    )


def _differs(read: Any, written: Any) -> Optional[str]:
    """What differs, beyond rounding, between the robot read and the one written, or None."""
    if [s.n_tendons for s in read.segments] != [s.n_tendons for s in written.segments]:
        return "tendon counts differ"
    for i, (x, y) in enumerate(zip(read.segments, written.segments)):
        gaps = [abs(math.remainder(u - v, 2.0 * math.pi)) for u, v in zip(x.tendon_angles, y.tendon_angles)]
        pairs = [(x.length, y.length), (x.tendon_radius, y.tendon_radius)] + [(g, 0.0) for g in gaps]
        if x.disks != y.disks or any(abs(u - v) > 1e-9 * max(1.0, abs(v)) for u, v in pairs):
            return f"segment {i + 1}: {x} against {y}"
    return None


def compare(
    robot: Any,
    *,
    tensions: Optional[Sequence[float]] = None,
    lengths: Optional[Sequence[float]] = None,
    q: Optional[Sequence[float]] = None,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
    gravity: Union[bool, Sequence[float]] = False,
    mjcf_options: Optional[Dict[str, Any]] = None,
    **solver_options: Any,
) -> ComparisonReport:
    """Compares tdcr with a MuJoCo disk chain of ``robot`` for one input.

    Give exactly one of:

    * ``tensions`` (n_tendons,) N: tendon pulls; MuJoCo (motor actuators) is solved for its
      static equilibrium, started from the constant-curvature fit of tdcr's prediction. The
      prediction (``predicted_*``, the report's headline) is :func:`tdcr.statics.statics` of the
      same chain, gravity and disk masses (:meth:`MujocoChain.predict`), or the κ = M/EI
      fallback named in ``prediction`` where statics cannot model the chain.
    * ``lengths`` (n_tendons,) m: base-referenced target lengths of pull-only position servos
      (see :func:`tdcr.mjcf.to_mjcf`); started from tdcr's disk-law configuration of them. A
      target the chain cannot reach within 1e-4 m is reported as not converged.
    * ``q`` (2m,) in the robot's convention: the MuJoCo joints are set from q (no solve).

    Builds and compiles the model on every call; use :class:`MujocoChain` to reuse it.
    ``mjcf_options`` go to :func:`tdcr.mjcf.to_mjcf`, ``solver_options`` to
    :func:`solve_equilibrium`. Returns a frozen :class:`ComparisonReport`.
    """
    actuation = "length" if lengths is not None else "tension"
    chain = MujocoChain(robot, disks_per_segment, bending_stiffness, actuation, gravity, **(mjcf_options or {}))
    return chain.compare(tensions=tensions, lengths=lengths, q=q, **solver_options)
