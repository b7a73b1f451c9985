"""The one configuration → qpos map of :mod:`tdcr.mujoco` (:meth:`MujocoModelMap.qpos_from_q`).

Between site planes k and k + 1 of segment i the disk law (ERRATA E7) turns the chain by
δ = κ_i·Δs_k about (−sin ψ_i, cos ψ_i, 0), ψ_i the physical bending direction. That rotation is
given to the joints between the planes: exactly to one ball joint (a unit quaternion) or to
three hinges with orthonormal axes (tdcr's hinge triples x, y, z among them: angles (a, b, c)
with R₁(a)·R₂(b)·R₃(c) the bend), to first order (least squares on the rotation vector) to any
other set of hinges (e.g. a hinge pair, which cannot bend without a twist).

Units are SI: m, 1/m, rad.
"""

from __future__ import annotations

import math
from typing import Any, List, Sequence

import numpy as np

__all__ = ["BALL", "bend_quaternion", "qpos_from_q", "xyz_angles"]

BALL = 1  # mjtJoint.mjJNT_BALL, checked against mujoco in from_model


def bend_quaternion(kappa: float, psi: float, ds: float) -> List[float]:
    """Unit quaternion [w, x, y, z] of the bend κ·ds about (−sin ψ, cos ψ, 0)."""
    half = 0.5 * kappa * ds
    return [math.cos(half), -math.sin(half) * math.sin(psi), math.sin(half) * math.cos(psi), 0.0]


def _matrix(quat: Sequence[float]) -> np.ndarray:
    w, x, y, z = quat
    return np.array(
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    )


def xyz_angles(quat: Sequence[float]) -> List[float]:
    """Angles (a, b, c) with Rx(a)·Ry(b)·Rz(c) the rotation of the unit quaternion [w, x, y, z]."""
    return _xyz_of_matrix(_matrix(quat))


def _xyz_of_matrix(r: np.ndarray) -> List[float]:
    return [
        math.atan2(-r[1, 2], r[2, 2]),
        math.asin(max(-1.0, min(1.0, float(r[0, 2])))),
        math.atan2(-r[0, 1], r[0, 0]),
    ]


def _hinge_angles(axes: np.ndarray, kappa: float, psi: float, ds: float) -> np.ndarray:
    """Angles of the hinges with ``axes`` (3, h), in the plane frame, that bend by κ·ds about
    (−sin ψ, cos ψ, 0): exact for three orthonormal axes (R_{Ae}(θ) = A·R_e(det A·θ)·Aᵀ), else
    first order (least squares on the rotation vector)."""
    if axes.shape == (3, 3) and np.allclose(axes.T @ axes, np.eye(3), atol=1e-12):
        det = float(np.linalg.det(axes))
        return det * np.asarray(_xyz_of_matrix(axes.T @ _matrix(bend_quaternion(kappa, psi, ds)) @ axes))
    rot = kappa * ds * np.array([-math.sin(psi), math.cos(psi), 0.0])
    return np.linalg.lstsq(axes, rot, rcond=None)[0]


def qpos_from_q(
    model: Any, q: np.ndarray, joints: Sequence[Any], disk_positions: np.ndarray, segment_end_disks: Sequence[int]
) -> np.ndarray:
    """qpos bending ``model``'s chain as the torsion-free q = [κ_i, ψ_i]: ``joints`` per plane
    interval (joint ids, type, hinge axes (3, h) in the plane frame), ``disk_positions`` the
    planes' arc lengths (m), ``segment_end_disks`` each segment's last plane. Every other
    coordinate keeps ``qpos0``."""
    qpos = np.array(model.qpos0, dtype=np.float64)
    s = np.asarray(disk_positions, dtype=np.float64)
    seg_of = np.searchsorted(np.asarray(segment_end_disks), np.arange(1, len(s)))
    for k, (jids, kind, axes) in enumerate(joints):
        i = int(seg_of[k])
        kappa, psi, ds = float(q[2 * i]), float(q[2 * i + 1]), float(s[k + 1] - s[k])
        if kind == BALL:
            adr = int(model.jnt_qposadr[jids[0]])
            qpos[adr : adr + 4] = bend_quaternion(kappa, psi, ds)
        elif len(jids):
            for j, th in zip(jids, _hinge_angles(np.asarray(axes, dtype=np.float64), kappa, psi, ds)):
                qpos[int(model.jnt_qposadr[j])] += th
    return qpos
