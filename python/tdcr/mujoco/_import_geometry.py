"""The geometry steps of :func:`tdcr.mujoco.from_model`, read at ``qpos0``: the site planes,
the tendon holes, the segments (a :class:`tdcr.Robot`), each plane's frame in its body, the
joints' positions between the planes, the actuators on the tendons and the termination chords.

Every step raises a ValueError naming what it found and why it breaks the reading (see the
module docstring of :mod:`tdcr.mujoco.model_map`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, List, Sequence, Tuple

import numpy as np

from ._import_chain import Reader, TendonPaths
from ._tensions import TRN_TENDON, motor_sign

__all__ = ["Planes", "Segments", "actuators", "joint_notes", "plane_offsets", "segments", "site_planes"]


@dataclass(frozen=True)
class Planes:
    """The site planes at ``qpos0``: the base plane's rotation and origin (world), each plane's
    axial position along the base's z axis (m), and each tendon's hole (x, y) in the base frame."""

    r0: np.ndarray
    o0: np.ndarray
    s: np.ndarray
    holes: Dict[int, np.ndarray]


@dataclass(frozen=True)
class Segments:
    """The segments read: the robot, each segment's last plane index, the tendons in tdcr order
    and what is uneven about the plane spacing (one entry per uneven segment)."""

    robot: Any
    ends: List[int]
    order: List[int]
    uneven: List[str]


def site_planes(r: Reader, data: Any, base: int, chain: List[int], tp: TendonPaths) -> Planes:
    """Each chain body's sites must lie in one plane perpendicular to the base's z axis, the
    planes in increasing order along it, and each tendon's holes on one line along it."""
    xpos, xmat = np.asarray(data.xpos), np.asarray(data.xmat).reshape(-1, 3, 3)
    r0, o0 = xmat[base], xpos[base]
    site_local = {s: r0.T @ (np.asarray(data.site_xpos)[s] - o0) for p in tp.paths.values() for s in p}
    plane_s = np.zeros(len(chain))
    tol = r.tol
    for k, body in enumerate(chain):
        zs = [site_local[tp.paths[t][k]][2] for t in tp.ids if len(tp.paths[t]) > k]
        if max(zs) - min(zs) > tol:
            raise ValueError(
                f"sites not in planes: the tendon sites on {r.body(body)} lie at axial "
                f"positions {min(zs):.6g}…{max(zs):.6g} m along the base's z axis "
                f"(spread {max(zs) - min(zs):.3g} m > {tol:g} m): a disk's holes "
                f"lie in one plane perpendicular to the backbone"
            )
        plane_s[k] = float(np.mean(zs))
    if np.any(np.diff(plane_s) <= tol):
        k = int(np.argmax(np.diff(plane_s) <= tol))
        raise ValueError(
            f"the site planes of {r.body(chain[k])} and {r.body(chain[k + 1])} are at "
            f"{plane_s[k]:.6g} and {plane_s[k + 1]:.6g} m along the base's z axis: "
            f"the chain must run along +z of the base body, straight at qpos0"
        )
    holes: Dict[int, np.ndarray] = {}
    for t in tp.ids:
        xy = np.array([site_local[s][:2] for s in tp.paths[t]])
        dist = np.linalg.norm(xy - xy[0], axis=1)
        if np.max(dist) > tol:
            k = int(np.argmax(dist))
            raise ValueError(
                f"tendons not sharing holes: {r.tendon(t)} has its hole at ({xy[0, 0]:.6g}, "
                f"{xy[0, 1]:.6g}) m on {r.body(chain[0])} but at ({xy[k, 0]:.6g}, {xy[k, 1]:.6g}) "
                f"m on {r.body(chain[k])}: a tendon keeps its hole through every disk (and the "
                f"chain must be straight at qpos0)"
            )
        holes[t] = xy.mean(axis=0)
    return Planes(r0=r0, o0=o0, s=plane_s, holes=holes)


def _segment(r: Reader, i: int, group: List[int], planes: Planes, prev: int, e: int, chain: List[int]) -> Any:
    """Segment i (0-based) from plane ``prev`` to plane ``e`` with the tendons ``group``."""
    import tdcr

    radii = np.array([float(np.hypot(*planes.holes[t])) for t in group])
    if len(group) < 3:
        raise ValueError(
            f"segment {i + 1} (ending on {r.body(chain[e])}) has "
            f"{len(group)} tendon(s) ({', '.join(r.tendon(t) for t in group)}); "
            f"tdcr needs at least 3 per segment"
        )
    if radii.max() - radii.min() > r.tol:
        lo, hi = int(np.argmin(radii)), int(np.argmax(radii))
        raise ValueError(
            f"unequal hole radii within segment {i + 1}: {r.tendon(group[lo])} at "
            f"{radii[lo]:.6g} m, {r.tendon(group[hi])} at {radii[hi]:.6g} m: tdcr's "
            f"segment has one tendon radius"
        )
    angles = [float(math.atan2(planes.holes[t][1], planes.holes[t][0]) % (2.0 * math.pi)) for t in group]
    try:
        return tdcr.Segment(
            float(planes.s[e] - planes.s[prev]), float(radii.mean()), tendon_angles=angles, disks=e - prev
        )
    except ValueError as exc:
        raise ValueError(
            f"segment {i + 1} (tendons {', '.join(r.tendon(t) for t in group)}) is not a tdcr segment: {exc}"
        ) from None


def segments(r: Reader, tp: TendonPaths, planes: Planes, chain: List[int]) -> Segments:
    """The segments: one ends at each site plane where tendons terminate; its tendons are the
    ones ending there, in MuJoCo id order."""
    import tdcr

    ends = sorted({len(tp.paths[t]) - 1 for t in tp.ids})
    groups = [sorted(t for t in tp.ids if len(tp.paths[t]) - 1 == e) for e in ends]
    segs, uneven, prev = [], [], 0
    for i, (e, group) in enumerate(zip(ends, groups)):
        segs.append(_segment(r, i, group, planes, prev, e, chain))
        gaps = np.diff(planes.s[prev : e + 1])
        if gaps.max() - gaps.min() > r.tol:
            uneven.append(f"segment {i + 1}: site planes {gaps.min():.6g}…{gaps.max():.6g} m apart")
        prev = e
    return Segments(robot=tdcr.Robot(segs), ends=ends, order=[t for g in groups for t in g], uneven=uneven)


def plane_offsets(data: Any, chain: List[int], planes: Planes) -> np.ndarray:
    """Each site plane's frame in its body's frame (n_planes, 4, 4): the body frame carried to
    the plane's centre with the base plane's orientation at ``qpos0``."""
    b = np.asarray(chain, dtype=np.int64)
    rb = np.asarray(data.xmat).reshape(-1, 3, 3)[b]  # body rotations, world
    centres = planes.o0 + np.outer(planes.s, planes.r0[:, 2])  # plane centres, world
    offsets = np.zeros((len(chain), 4, 4))
    offsets[:, :3, :3] = np.swapaxes(rb, 1, 2) @ planes.r0
    offsets[:, :3, 3] = np.einsum("kji,kj->ki", rb, centres - np.asarray(data.xpos)[b])
    offsets[:, 3, 3] = 1.0
    return offsets


def joint_notes(r: Reader, data: Any, planes: Planes, ends: List[int], joints: Sequence[Any]) -> List[str]:
    """A note per segment whose joints are off the midpoint between their site planes, where
    the disk law (ERRATA E7) puts each chord's joint."""
    anchor = np.asarray(data.xanchor)
    s, notes, prev = planes.s, [], 0
    for i, e in enumerate(ends):
        off = [
            abs(float((planes.r0.T @ (anchor[j] - planes.o0))[2]) - 0.5 * (s[k] + s[k + 1]))
            for k in range(prev, e)
            for j in joints[k][0]
        ]
        if off and max(off) > r.tol:
            notes.append(
                f"segment {i + 1}: joints up to {max(off):.3g} m off the midpoint between "
                f"their site planes, where tdcr's disk law puts them"
            )
        prev = e
    return notes


def actuators(r: Reader, order: List[int], notes: List[str]) -> Tuple[List[int], List[str], List[float]]:
    """Per tdcr tendon: the id of the (first) actuator on it or −1, its kind (``"motor"``,
    ``"position"``, ``"other"``, ``"none"``) and, for a motor, ``tension = sign·ctrl``'s sign."""
    mj, model = r.mj, r.model
    acts, kinds, signs = [], [], []
    for t in order:
        on = [
            a
            for a in range(model.nu)
            if int(model.actuator_trntype[a]) == TRN_TENDON and int(model.actuator_trnid[a, 0]) == t
        ]
        if len(on) > 1:
            notes.append(f"{r.tendon(t)} has {len(on)} actuators; the first, {on[0]}, is used to set tensions")
        if not on:
            acts.append(-1)
            kinds.append("none")
            signs.append(math.nan)
            continue
        a = on[0]
        fixed = int(model.actuator_gaintype[a]) == int(mj.mjtGain.mjGAIN_FIXED)
        nobias = int(model.actuator_biastype[a]) == int(mj.mjtBias.mjBIAS_NONE)
        affine = int(model.actuator_biastype[a]) == int(mj.mjtBias.mjBIAS_AFFINE)
        acts.append(a)
        if fixed and nobias and int(model.actuator_dyntype[a]) == int(mj.mjtDyn.mjDYN_NONE):
            kinds.append("motor")
            signs.append(motor_sign(model, a))
        else:
            kinds.append("position" if fixed and affine else "other")
            signs.append(math.nan)
    return acts, kinds, signs


def termination_lengths(data: Any, tp: TendonPaths, order: List[int]) -> np.ndarray:
    """Per tdcr tendon, the constant length (m) of its chords from its last hole through its
    termination sites (0 without them): MuJoCo's ``ten_length`` minus tdcr's base-referenced one."""
    sites = np.asarray(data.site_xpos)
    out = []
    for t in order:
        p = sites[[tp.paths[t][-1], *tp.terminations.get(t, [])]]
        out.append(float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))))
    return np.array(out)
