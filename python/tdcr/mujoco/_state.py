"""The steps a :class:`~tdcr.mujoco.MujocoModelMap` and a :class:`~tdcr.mujoco.MujocoChain`
(the map of tdcr's own model) share: reading a state (:func:`measure_state`), recovering (κ, φ)
from its tendon lengths (:func:`recover_q`), assembling the report (:func:`compare_state`) and
settling the model under motor pulls (:func:`solve_tensions`; length targets:
:func:`tdcr.mujoco.servo.solve_lengths`).

Units are SI: m, rad, N.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Optional, Sequence, Tuple

import numpy as np

from ._util import _to_physical
from .equilibrium import EquilibriumResult, solve_equilibrium
from .prediction import Prediction, predict_model
from .report import ComparisonReport, _assemble, _Measured

__all__ = ["compare_state", "measure_state", "recover_q", "solve_tensions"]


def measure_state(mp: Any, data: Any) -> _Measured:
    """What a comparison reads from an evaluated ``data``: the site-plane frames, the tendon
    lengths (whole and within each tendon's own segment, split at the site planes) and pulls."""
    sites = np.asarray(data.site_xpos)
    ends = (0,) + mp.segment_end_disks
    seg_len = np.zeros(len(mp.tendon_ids))
    k = 0
    for i, seg in enumerate(mp.robot.segments):
        for _ in range(seg.n_tendons):
            p = sites[list(mp.disk_sites[k][ends[i] : ends[i + 1] + 1])]
            seg_len[k] = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
            k += 1
    return _Measured(
        frames=mp.disk_frames(data),
        ten_length=np.array(np.asarray(data.ten_length)[list(mp.tendon_ids)]),
        seg_len=seg_len,
        tensions=mp.tensions(data),
        disk_s=np.asarray(mp.disk_positions),
    )


def recover_q(mp: Any, seg_len: np.ndarray, law: Sequence[Optional[int]]) -> np.ndarray:
    """Torsion-free (κ, φ) from each tendon's length inside its own segment, by the core's
    inverse map with segment i's tendon law ``law[i]`` (None: continuous arcs, eq 26 with
    atan2 and 31, which returns κ′ = 2 tan(δ/2)/ds for disk chords; n: the disk chord law of
    ERRATA E7). The tolerance is loose on purpose: chords are shorter than arcs, and reporting
    that mismatch is the point of the comparison."""
    import tdcr

    r = tdcr.Robot(
        [
            tdcr.Segment(s.length, s.tendon_radius, tendon_angles=list(s.tendon_angles), disks=law[i])
            for i, s in enumerate(mp.robot.segments)
        ],
        convention="torsion_free",
    )
    return np.asarray(r.configuration(seg_len, "segment", tolerance=0.5), dtype=np.float64)


def compare_state(mp: Any, meas: _Measured, *, robot: Any, **report: Any) -> ComparisonReport:
    """The report of the state ``meas`` was read from, for ``robot`` (the map's robot, or the
    robot a tdcr chain was written from, in its own convention and tendon laws); ``report``:
    the rest of :func:`tdcr.mujoco.report._assemble`'s arguments."""
    return _assemble(
        robot=robot,
        phys=mp.robot,
        counts=[s.disks for s in mp.robot.segments],
        meas=meas,
        recover=lambda law: recover_q(mp, meas.seg_len, law),
        **report,
    )


def solve_tensions(
    mp: Any,
    tensions: Any,
    data: Any,
    qpos: Any,
    solver_options: Mapping[str, Any],
    *,
    robot: Any = None,
    pick: Optional[Callable[[np.ndarray], np.ndarray]] = None,
) -> Tuple[EquilibriumResult, Optional[Prediction]]:
    """The equilibrium under motor pulls ``tensions`` (N, tdcr order), ``data`` left at it,
    and tdcr's prediction (of ``robot``, default the map's) when it made the start: ``qpos``,
    or :meth:`MujocoModelMap.qpos_from_q` of the prediction, passed through ``pick`` (e.g. a
    warm start) if given."""
    ctrl = mp.ctrl_from_tensions(tensions)
    for k, a in enumerate(mp.actuator_ids):
        data.ctrl[a] = ctrl[k]
    pred = None
    if qpos is None:
        pred = predict_model(mp, tensions, data=data, robot=robot)
        qpos = mp.qpos_from_q(_to_physical(pred.q, (robot or mp.robot).convention))
        if pick is not None:
            qpos = pick(qpos)
    return solve_equilibrium(mp.model, data, qpos, **solver_options), pred
