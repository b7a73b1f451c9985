"""The joints of an imported MuJoCo model as :func:`tdcr.statics.statics` models them.

Between neighbouring site planes a TDCR model has one ball joint (tdcr's own chain) or a
sequence of hinges: a hinge pair (a universal joint, e.g. x then −y) or a hinge triple. Statics
takes either (``joints=`` for hinges) when every joint sits on the backbone halfway between its
two planes and its spring reference is the straight pose. :func:`read_hinges` reads the hinges
of a :class:`~tdcr.mujoco.model_map.MujocoModelMap`, or says why statics cannot take them.

Units are SI: m, rad, N·m/rad.
"""

from __future__ import annotations

import math
from typing import Any, List, Optional, Tuple

import numpy as np

from ._util import import_mujoco

__all__ = ["interval_joints", "read_hinges", "read_stiffness", "refit_assumption"]


def interval_joints(mp: Any) -> List[List[int]]:
    """Every joint id (any type) on the bodies from each site plane's body up to, not
    including, the previous plane's body, per plane interval, in MuJoCo's order (parent body
    first, then each body's joints in order)."""
    model = mp.model
    out: List[List[int]] = []
    bodies = list(mp.disk_bodies)
    for k in range(1, len(bodies)):
        chain = []
        b = bodies[k]
        while b != bodies[k - 1] and b > 0:
            chain.append(b)
            b = int(model.body_parentid[b])
        ids: List[int] = []
        for body in reversed(chain):
            adr, num = int(model.body_jntadr[body]), int(model.body_jntnum[body])
            ids.extend(range(adr, adr + num))
        out.append(ids)
    return out


def read_hinges(mp: Any) -> Tuple[Optional[List[np.ndarray]], str]:
    """The hinges of ``mp``'s model for :func:`tdcr.statics.statics` ``joints=`` (one (h, 4)
    array of rows (axis in the plane frame, stiffness N·m/rad) per plane interval), or None and
    ``""`` for a chain of one ball joint per interval (statics' default joints), or None and the
    reason why statics cannot model the joints.

    At ``qpos0`` every plane frame has the base plane's orientation, so a hinge's axis in the
    frame its predecessors leave is its axis there in the base plane's frame
    (``mp.joint_axes``).
    """
    mj = import_mujoco()
    model = mp.model
    hinge, ball = int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_BALL)
    per = interval_joints(mp)
    n_robot = sum(len(x) for x in per)
    if n_robot != model.njnt:
        return None, (
            f"the model has {model.njnt} joints, {model.njnt - n_robot} of them off the robot's "
            f"backbone; statics models the backbone's joints only"
        )
    types = [[int(model.jnt_type[j]) for j in ids] for ids in per]
    if all(t == [ball] for t in types):
        return None, ""
    s = np.asarray(mp.disk_positions)
    scale = max(float(mp.robot.total_length), 1.0)
    rows: List[np.ndarray] = []
    for k, ids in enumerate(per):
        bad = [j for j, t in zip(ids, types[k]) if t != hinge]
        if bad:
            kind = "ball" if int(model.jnt_type[bad[0]]) == ball else "slide or free"
            return None, (
                f"joint {bad[0]} between site planes {k} and {k + 1} is a {kind} joint in a chain "
                f"of hinges; statics models either one ball joint or only hinges between planes"
            )
        mid = np.array([0.0, 0.0, 0.5 * (s[k] + s[k + 1])])
        interval = []
        for j in ids:
            anchor = mp.joint_anchors[j]
            if np.linalg.norm(anchor - mid) > 1e-9 * scale:
                return None, (
                    f"hinge {j} is at {np.round(anchor, 9).tolist()} m in the base plane's frame, "
                    f"not on the axis halfway between its site planes ({mid.tolist()} m), where "
                    f"statics puts every joint"
                )
            adr = int(model.jnt_qposadr[j])
            if abs(float(model.qpos_spring[adr]) - float(model.qpos0[adr])) > 1e-12:
                return None, f"hinge {j} has a spring reference other than the straight pose (qpos0)"
            axis = mp.joint_axes[j]
            interval.append([*axis, float(model.jnt_stiffness[j])])
        rows.append(np.array(interval, dtype=np.float64).reshape(-1, 4))
    return rows, ""


def refit_assumption(mp: Any) -> str:
    """What :meth:`~tdcr.mujoco.model_map.MujocoModelMap.compare`'s refit assumes of ``mp``'s
    model, and what in the model differs from it (the report's ``refit_assumption``)."""
    mj = import_mujoco()
    model = mp.model
    text = (
        "each segment is a discrete constant-curvature chain (the disk law, ERRATA E7, with "
        "disk_frames as its forward map): exact for a MuJoCo state that is such a chain"
    )
    hinge = int(mj.mjtJoint.mjJNT_HINGE)
    differs = []
    per = interval_joints(mp)
    counts = sorted({sum(int(model.jnt_type[j]) == hinge for j in ids) for ids in per} - {0})
    if counts:
        differs.append(
            f"its joints are hinges ({'/'.join(map(str, counts))} per plane interval): a hinge pair "
            f"bends with a twist about the backbone (Rx(a)·Ry(b) is not a pure bend) and is not "
            f"isotropic, so its equilibria are not exactly such chains and the refit error "
            f"measures that difference"
        )
    if not mp.uniform_spacing:
        differs.append("its site planes are unevenly spaced; the disk law takes them even (ℓ/n)")
    if any("midpoint" in n for n in mp.notes):
        differs.append("some joints are off the midpoint between their planes, where the disk law puts them")
    if np.any(np.asarray(model.opt.gravity)):
        differs.append("under gravity a segment's curvature varies along it")
    return text + ("; this model differs: " + "; ".join(differs) if differs else "")


def read_stiffness(
    mj: Any,
    model: Any,
    path: List[int],
    chain: List[int],
    plane_s: np.ndarray,
    ends: List[int],
    offsets: np.ndarray,
    notes: List[str],
    bname: Any,
) -> Tuple[List[float], List[float], list]:
    """EI and GJ per segment from the joints between consecutive site planes, and, for each
    plane interval, (joint ids, kind, axes in the plane frame) for :meth:`MujocoModelMap.qpos_from_q`."""
    hinge, ball = int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_BALL)
    pos_in_path = {b: k for k, b in enumerate(path)}
    joints = []
    bend_k: List[List[float]] = []
    tors_k: List[List[float]] = []
    for k in range(1, len(chain)):
        lo, hi = pos_in_path[chain[k - 1]], pos_in_path[chain[k]]
        jids: List[int] = []
        for b in path[lo + 1 : hi + 1]:
            adr, num = int(model.body_jntadr[b]), int(model.body_jntnum[b])
            jids.extend(range(adr, adr + num))
        ds = float(plane_s[k] - plane_s[k - 1])
        rot = offsets[k][:3, :3]  # plane frame in the body frame (of the plane's body)
        kb, kt, axes, kind = [], [], [], hinge
        for j in jids:
            jt = int(model.jnt_type[j])
            stiff = float(model.jnt_stiffness[j])
            if jt == ball:
                kind = ball
                kb.append(stiff * ds)
                kt.append(stiff * ds)
            elif jt == hinge:
                ax = rot.T @ np.asarray(model.jnt_axis[j], dtype=np.float64)
                axes.append(ax)
                (kt if abs(ax[2]) > 0.5 else kb).append(stiff * ds)
            else:
                notes.append(
                    f"joint {j} of {bname(int(model.jnt_bodyid[j]))} is neither a hinge "
                    f"nor a ball joint; it is not read as a bending joint"
                )
        if kind == ball:
            jids = [j for j in jids if int(model.jnt_type[j]) == ball][:1]
            axes_arr = np.zeros((3, 0))
        else:
            jids = [j for j in jids if int(model.jnt_type[j]) == hinge]
            axes_arr = np.array(axes).T if axes else np.zeros((3, 0))
        joints.append((tuple(jids), kind, axes_arr))
        bend_k.append(kb)
        tors_k.append(kt)
    bend: List[float] = []
    tors: List[float] = []
    prev = 0
    for i, e in enumerate(ends):
        kb = [x for k in range(prev, e) for x in bend_k[k]]
        kt = [x for k in range(prev, e) for x in tors_k[k]]
        for label, vals, out in (("bending", kb, bend), ("torsion", kt, tors)):
            if not vals:
                out.append(math.nan)
                continue
            v = np.asarray(vals)
            if v.max() - v.min() > 1e-9 * max(abs(v.max()), 1e-300):
                notes.append(
                    f"segment {i + 1}: {label} stiffness varies along the segment "
                    f"({v.min():.6g}…{v.max():.6g} N·m² as stiffness × spacing); the "
                    f"mean is the segment's {label} stiffness (hinge statics takes each hinge's own)"
                )
            out.append(float(v.mean()))
        prev = e
    return bend, tors, joints
