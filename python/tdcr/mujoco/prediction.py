"""tdcr's prediction of a MuJoCo equilibrium from the tendon tensions (the ``predicted_*`` side
of a :class:`~tdcr.mujoco.report.ComparisonReport`).

The prediction is the disk-chain statics :func:`tdcr.statics.statics`, which models exactly the
chain :func:`tdcr.mjcf.to_mjcf` writes (ball joints of isotropic stiffness EI/ds, GJ = EI, or
hinge triples with a torsion stiffness, the tendon chords, each disk's weight at its origin), and
imported chains of ball joints or hinges (hinge pairs, triples: ``statics(joints=…)``), with a
wrench on the end disk as statics' tip load. Where a model has something ``statics`` does not
model (per-disk masses varying within a segment, uneven disk spacing, joints off the midpoint
between planes, other joints or passive forces, applied wrenches other than one on the end
disk), or where
``statics`` does not converge, the prediction falls back to
:func:`predict_moment_over_stiffness` (κ = M/EI per segment, no gravity) and the report's
``prediction`` text says so and why: the fallback is never silent.

Units are SI: m, N, N·m, kg, m/s², rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from .._validate import real_array
from ..statics import statics
from .joint_model import read_hinges

__all__ = ["Prediction", "predict", "predict_model", "predict_moment_over_stiffness"]

STATICS = "disk-chain statics (tdcr.statics)"
FALLBACK = "κ = M/EI (fallback"


@dataclass(frozen=True)
class Prediction:
    """tdcr's prediction from the tensions.

    Attributes:
        q: (2m,) predicted configuration (robot's convention): ``statics.q`` (the per-segment fit
            of the predicted disks) or κ = M/EI.
        text: how it was made, in words (the report's ``prediction``); a fallback starts with
            ``"κ = M/EI (fallback"`` and gives the reason.
        statics: the converged :class:`tdcr.statics.StaticsResult`, or None for the fallback.
    """

    q: np.ndarray
    text: str
    statics: Optional[Any]


def predict_moment_over_stiffness(robot: Any, tensions: np.ndarray, bending_stiffness: Sequence[float]) -> np.ndarray:
    """κ = M/EI per segment (robot's convention), the fallback prediction.

    M is the moment about the backbone of every tendon through the segment (its own and the
    distal ones), from straight-chain moment arms; EI ``bending_stiffness[i]`` (N·m²). Gravity,
    torsion and the growth of the chords' moment arm as the chain bends are not modelled (κ comes
    out 1–5 % low against the disk chain). A segment of EI = 0 is predicted straight.
    """
    tensions = np.asarray(tensions, dtype=np.float64)
    ei = np.asarray(bending_stiffness, dtype=np.float64)
    return np.asarray(_core._moment_over_stiffness(robot, tensions, ei), dtype=np.float64)


def check_tensions(tensions: Any, n: int) -> np.ndarray:
    """``tensions`` as a float (n,) array, or ValueError/TypeError naming the argument."""
    u = np.asarray(real_array("tensions", tensions, "N"), dtype=np.float64).reshape(-1)
    if u.shape != (n,):
        raise ValueError(f"tensions: expected shape ({n},) (one per tendon), got {np.shape(tensions)}")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"tensions: expected finite values (N), got {u.tolist()}")
    return u


def _fallback(robot: Any, tensions: np.ndarray, ei: Sequence[float], why: str) -> Prediction:
    ei = [x if math.isfinite(x) else 0.0 for x in ei]
    q = predict_moment_over_stiffness(robot, tensions, ei)
    return Prediction(q=q, text=f"{FALLBACK}: {why}; gravity and tip loads not modelled)", statics=None)


def predict(
    robot: Any,
    tensions: Any,
    *,
    disks_per_segment: Sequence[int],
    bending_stiffness: Sequence[float],
    disk_mass: Sequence[float],
    gravity: Any,
    tip_force: Any = None,
    tip_moment: Any = None,
    unsupported: str = "",
    joints: Any = None,
) -> Prediction:
    """tdcr's prediction of the equilibrium under ``tensions`` (N): :func:`tdcr.statics.statics`
    with these options (``tip_force``, ``tip_moment``: (3,) N and N·m on the end disk at its
    origin, base frame, or None), or the κ = M/EI fallback if ``unsupported`` (why statics
    cannot model the MuJoCo model) is non-empty, EI is not positive, or statics does not
    converge."""
    ei = [float(x) for x in bending_stiffness]
    tensions = check_tensions(tensions, robot.n_tendons)
    if not unsupported and np.any(tensions < 0.0):
        k = int(np.argmin(tensions))
        unsupported = (
            f"tendon {k} pushes ({tensions[k]:.6g} N < 0, e.g. a MuJoCo state with "
            f"the motor driven the other way); statics takes pulls only"
        )
    if not unsupported and not all(math.isfinite(x) and x > 0.0 for x in ei):
        unsupported = f"bending stiffness {ei} N·m² is not positive in every segment"
    if unsupported:
        return _fallback(robot, tensions, ei, unsupported)
    g = np.asarray(gravity, dtype=np.float64)
    res = statics(
        robot,
        tensions,
        disks_per_segment=list(disks_per_segment),
        bending_stiffness=ei,
        disk_mass=[float(x) for x in disk_mass],
        gravity=g if np.any(g) else None,
        joints=joints,
        tip_force=tip_force,
        tip_moment=tip_moment,
    )
    if not res.converged:
        return _fallback(robot, tensions, ei, f"statics did not converge: {res.reason}")
    grav = "gravity ({:.6g}, {:.6g}, {:.6g}) m/s²".format(*g) if np.any(g) else "no gravity"
    kind = "" if joints is None else "hinge joints, "
    for name, v, unit in (("tip force", tip_force, "N"), ("tip moment", tip_moment, "N·m")):
        if v is not None and np.any(np.asarray(v)):
            x, y, z = (float(c) for c in np.asarray(v, dtype=np.float64))
            grav += f", {name} ({x:.6g}, {y:.6g}, {z:.6g}) {unit}"
    return Prediction(q=np.asarray(res.q, dtype=np.float64), text=f"{STATICS}, {kind}{grav}", statics=res)


def tip_wrench(
    model: Any, data: Any, bodies: Any, centre: np.ndarray, rotation: np.ndarray
) -> Tuple[Optional[np.ndarray], Optional[np.ndarray], str]:
    """The applied wrench of ``data`` as statics' tip load: (tip_force, tip_moment, "") in the
    base frame (``rotation``: base → world), None for none, or (None, None, reason) where
    statics cannot take it. Statics takes a force and moment on the end disk at its origin:
    ``xfrc_applied`` only on the end disk's body ``bodies[-1]`` (MuJoCo applies it at the
    body's centre of mass, which must then be the disk's origin ``centre``, in the body frame,
    unless the force is zero), and no ``qfrc_applied``."""
    if data is None:
        return None, None, ""
    if np.any(np.asarray(data.qfrc_applied)):
        return None, None, "data.qfrc_applied is set; statics takes a tip wrench only, not joint forces"
    xfrc = np.asarray(data.xfrc_applied, dtype=np.float64)
    end = int(bodies[-1])
    others = [b for b in np.nonzero(np.any(xfrc != 0.0, axis=1))[0] if int(b) != end]
    if others:
        return (
            None,
            None,
            (
                f"data.xfrc_applied is set on body {int(others[0])}, not only on the end disk's body "
                f"{end}; statics takes a wrench on the end disk only"
            ),
        )
    w = xfrc[end]
    if not np.any(w):
        return None, None, ""
    if np.any(w[:3]) and np.linalg.norm(np.asarray(model.body_ipos)[end] - centre) > 1e-9:
        return (
            None,
            None,
            (
                f"the end disk's body {end} has its centre of mass, where MuJoCo applies xfrc_applied, "
                f"off the disk's origin, where statics applies the tip force"
            ),
        )
    return rotation.T @ w[:3], rotation.T @ w[3:], ""


def segment_masses(masses: np.ndarray, counts: Sequence[int]) -> Tuple[List[float], str]:
    """Per-segment disk masses from one mass per moving disk and ``""``, or ``[]`` and the
    reason why the masses vary within a segment (which statics does not model)."""
    out, start = [], 0
    for i, c in enumerate(counts):
        mk = np.asarray(masses[start : start + c], dtype=np.float64)
        start += c
        if mk.max() - mk.min() > 1e-12 * max(abs(float(mk.max())), 1e-300):
            return [], (
                f"per-disk masses vary within segment {i + 1} ({mk.min():.6g}…"
                f"{mk.max():.6g} kg); statics takes one disk mass per segment"
            )
        out.append(float(mk.mean()))
    return out, ""


def external_statics_options(mp: Any, data: Any = None) -> Tuple[dict, str]:
    """The :func:`predict` options of an imported model (:class:`MujocoModelMap`), or the reason
    why statics cannot model it. Statics models: evenly spaced site planes; between neighbouring
    planes either one ball joint of stiffness EI/ds uniform in the segment, or only hinges (a
    hinge pair, a hinge triple, any axes and stiffnesses: :mod:`~tdcr.mujoco.joint_model`), all
    on the axis halfway between the planes with spring reference at the straight pose; no other
    joints in the model; no tendon springs; under gravity every
    moving mass on a site-plane body with its centre of mass at the plane centre, uniform in
    the segment; in ``data`` no ``qfrc_applied`` and ``xfrc_applied`` on the end disk's body
    only, at the plane centre (then statics' tip force and moment, see ``tip_wrench``)."""
    model, robot = mp.model, mp.robot
    if not mp.uniform_spacing:
        return {}, mp.spacing_message
    r0 = mp.base_frame[:3, :3]
    hinges, why = read_hinges(mp)
    if why:
        return {}, why
    force, moment, why = tip_wrench(model, data, mp.disk_bodies, mp.plane_offsets[-1][:3, 3], r0)
    if why:
        return {}, why
    ei = list(mp.bending_stiffness)
    if hinges is None:
        why = _ball_joints(mp)
        if why:
            return {}, why
    if np.any(np.asarray(model.tendon_stiffness)[list(mp.tendon_ids)] != 0.0):
        return {}, "a mapped tendon has a spring (tendon stiffness ≠ 0), which statics omits"
    g = r0.T @ np.asarray(model.opt.gravity, dtype=np.float64)
    masses = [0.0] * robot.n_segments
    if np.any(g):
        masses, why = _plane_masses(mp)
        if why:
            return {}, why
    options = {
        "disks_per_segment": [s.disks for s in robot.segments],
        "bending_stiffness": ei,
        "disk_mass": masses,
        "gravity": g,
        "tip_force": force,
        "tip_moment": moment,
    }
    if hinges is not None:
        # EI only sets statics' start (κ = M/EI): any positive value where a segment has no
        # bending hinge; a zero EI (hinges without stiffness) stays, and predict falls back
        options["bending_stiffness"] = [x if math.isfinite(x) else 1.0 for x in ei]
        options["joints"] = hinges
    return options, ""


def _plane_masses(mp: Any) -> Tuple[List[float], str]:
    """One disk mass per segment (kg), or the reason why statics cannot take the model's masses:
    every moving mass on a site-plane body, its centre of mass at the plane centre, uniform in
    the segment."""
    model = mp.model
    planes = {b: k for k, b in enumerate(mp.disk_bodies)}
    # bodies are numbered parents first: one pass finds the ones below the base behind a joint
    below = np.zeros(model.nbody, dtype=bool)
    moving = np.zeros(model.nbody, dtype=bool)
    below[0] = mp.base_body == 0
    for b in range(1, model.nbody):
        p = int(model.body_parentid[b])
        below[b] = b == mp.base_body or below[p]
        moving[b] = below[b] and b != mp.base_body and (moving[p] or int(model.body_jntnum[b]) > 0)
    for b in (int(x) for x in np.nonzero(moving & (np.asarray(model.body_mass) != 0.0))[0]):
        plane = planes.get(b)
        if plane is None or plane == 0:
            return [], (
                f"body {b} has mass {float(model.body_mass[b]):.6g} kg off the "
                f"site-plane bodies; statics puts each disk's weight at its plane "
                f"centre"
            )
        if np.linalg.norm(np.asarray(model.body_ipos)[b] - mp.plane_offsets[plane][:3, 3]) > 1e-9:
            return [], (
                f"body {b}'s centre of mass is not at its site plane's centre; statics puts each disk's weight there"
            )
    body_mass = np.asarray(model.body_mass)[list(mp.disk_bodies[1:])]
    return segment_masses(body_mass, [s.disks for s in mp.robot.segments])


def _ball_joints(mp: Any) -> str:
    """Why the ball joints of ``mp``'s model (one per plane interval) are not statics' ball
    joints (on the axis halfway between the planes, EI/ds uniform per segment, spring reference
    the straight pose), or ``""``."""
    model = mp.model
    s = np.asarray(mp.disk_positions)
    seg_of = np.searchsorted(np.asarray(mp.segment_end_disks), np.arange(1, len(s)))
    ei = np.asarray(mp.bending_stiffness, dtype=np.float64)[seg_of]
    j = np.array([jids[0] for jids, _, _ in mp.bending_joints], dtype=np.int64)
    mid = np.zeros((len(j), 3))
    mid[:, 2] = 0.5 * (s[:-1] + s[1:])
    off = np.linalg.norm(mp.joint_anchors[j] - mid, axis=1) > 1e-9 * max(mp.robot.total_length, 1.0)
    ki = np.asarray(model.jnt_stiffness, dtype=np.float64)[j] * np.diff(s)
    uneven = np.abs(ki - ei) > 1e-9 * np.abs(ei)
    adr = np.asarray(model.jnt_qposadr)[j][:, None] + np.arange(4)
    spring = np.max(np.abs(np.asarray(model.qpos_spring)[adr] - [1.0, 0.0, 0.0, 0.0]), axis=1) > 1e-12
    for k in np.nonzero(off | uneven | spring)[0][:1]:
        if off[k]:
            return (
                f"ball joint {j[k]} is at {np.round(mp.joint_anchors[j[k]], 9).tolist()} m in the base "
                f"plane's frame, not on the axis halfway between its site planes "
                f"({mid[k].tolist()} m), where statics puts it"
            )
        if uneven[k]:
            return f"joint stiffness varies within segment {seg_of[k] + 1}; statics takes one EI per segment"
        return f"ball joint {j[k]} has a spring reference other than the straight pose"
    return ""


def predict_model(mp: Any, tensions: Any, *, data: Any = None, robot: Any = None) -> Prediction:
    """:meth:`MujocoModelMap.predict` of ``mp`` under ``tensions`` (N, tdcr order) with the
    wrench of ``data``, made for ``robot`` (default ``mp.robot``; a tdcr chain passes the robot
    it was written from, so that q and the statics result are in that robot's convention): the
    options of :func:`external_statics_options`, or the κ = M/EI fallback with their reason."""
    robot = mp.robot if robot is None else robot
    u = check_tensions(tensions, robot.n_tendons)
    options, why = external_statics_options(mp, data)
    if why:
        options = {
            "disks_per_segment": [s.disks for s in mp.robot.segments],
            "bending_stiffness": list(mp.bending_stiffness),
            "disk_mass": [0.0] * robot.n_segments,
            "gravity": [0.0, 0.0, 0.0],
        }
    return predict(robot, u, unsupported=why, **options)
