"""The simulated scene of :func:`tdcr.mujoco.execute`: obstacles as MuJoCo geoms (via
``mujoco.MjSpec``), contact between the disks and the obstacles only, and a stable timestep.

Units are SI: m, s, kg, N.
"""

from __future__ import annotations

import math
from typing import Any, Sequence, Tuple

import numpy as np

from ..obstacles import Box, Capsule, Sphere

__all__ = ["CONTACT_BIT", "add_obstacles", "obstacle_geom_name", "obstacle_of_geom", "stable_timestep"]

#: The contype/conaffinity bit of disk–obstacle contacts: disk geoms get it in ``contype``,
#: obstacle geoms in ``conaffinity`` (and ``contype = 0``), so obstacles touch disks only.
CONTACT_BIT = 1 << 20

#: Fraction of the explicit-stability limit 2/ω_max used as the timestep.
_SAFETY = 0.5
#: Largest timestep chosen (s).
_MAX_TIMESTEP = 1e-3


def obstacle_geom_name(k: int) -> str:
    """Name of the geom of ``obstacles[k]`` in the simulated scene."""
    return f"obstacle_{int(k)}"


def obstacle_of_geom(mj: Any, model: Any, n: int) -> np.ndarray:
    """Per geom of ``model``, the index of the obstacle it is (of ``n``), or −1."""
    out = np.full(model.ngeom, -1, dtype=np.int64)
    for k in range(n):
        out[mj.mj_name2id(model, mj.mjtObj.mjOBJ_GEOM, obstacle_geom_name(k))] = k
    return out


def _quat(mj: Any, rotation: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mj.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=np.float64).reshape(9))
    return q


def _to_world(base: np.ndarray, p: np.ndarray) -> np.ndarray:
    return base[:3, :3] @ np.asarray(p, dtype=np.float64) + base[:3, 3]


def add_obstacles(mj: Any, spec: Any, obstacles: Sequence[Any], base: np.ndarray, disk_geoms: Sequence[str]) -> None:
    """Adds every obstacle as a world geom of ``spec`` and enables disk–obstacle contact.

    ``obstacles`` are in the robot's base frame, whose world pose is ``base`` (4, 4). The geoms
    named in ``disk_geoms`` get :data:`CONTACT_BIT` in ``contype``; obstacles get
    ``contype = 0, conaffinity = CONTACT_BIT`` and MuJoCo's default contact parameters. When the
    model has contact disabled (tdcr's chains, many imported models), it is enabled for the
    obstacles and every existing geom gets ``contype = conaffinity = 0`` first, so that the
    model's own geoms still never touch each other; a model with contact on keeps its own.
    """
    if not obstacles:
        return
    flag = int(mj.mjtDisableBit.mjDSBL_CONTACT)
    if int(spec.option.disableflags) & flag:
        # the model had contact off: turning it on for the obstacles must not turn on contacts
        # among the model's own geoms
        for g in spec.geoms:
            g.contype, g.conaffinity = 0, 0
        spec.option.disableflags = int(spec.option.disableflags) & ~flag
    by_name = {g.name: g for g in spec.geoms}
    for name in disk_geoms:
        by_name[name].contype = int(by_name[name].contype) | CONTACT_BIT
    rot = base[:3, :3]
    for k, o in enumerate(obstacles):
        common = dict(name=obstacle_geom_name(k), contype=0, conaffinity=CONTACT_BIT, rgba=[0.85, 0.4, 0.3, 0.5])
        if isinstance(o, Sphere):
            spec.worldbody.add_geom(
                type=mj.mjtGeom.mjGEOM_SPHERE, size=[o.radius, 0, 0], pos=_to_world(base, o.center), **common
            )
        elif isinstance(o, Capsule):
            a, b = _to_world(base, o.a), _to_world(base, o.b)
            if np.linalg.norm(b - a) == 0.0:  # a capsule of zero length is a sphere
                spec.worldbody.add_geom(type=mj.mjtGeom.mjGEOM_SPHERE, size=[o.radius, 0, 0], pos=a, **common)
            else:
                spec.worldbody.add_geom(
                    type=mj.mjtGeom.mjGEOM_CAPSULE, size=[o.radius, 0, 0], fromto=np.concatenate([a, b]), **common
                )
        elif isinstance(o, Box):
            spec.worldbody.add_geom(
                type=mj.mjtGeom.mjGEOM_BOX,
                size=np.asarray(o.half_extents, dtype=np.float64),
                pos=_to_world(base, o.center),
                quat=_quat(mj, rot @ np.asarray(o.rotation)),
                **common,
            )
        else:  # pragma: no cover - plans hold only these
            raise TypeError(f"obstacles[{k}]: expected tdcr.Sphere, Capsule or Box, got {type(o).__name__}")


def _dense_tendon_jacobian(model: Any, data: Any) -> np.ndarray:
    """``data.ten_J`` as a dense (ntendon, nv) array (MuJoCo stores it row-sparse)."""
    j = np.zeros((model.ntendon, model.nv))
    nnz = np.asarray(model.ten_J_rownnz)
    adr = np.asarray(model.ten_J_rowadr)
    col = np.asarray(model.ten_J_colind)
    val = np.asarray(data.ten_J)
    for t in range(model.ntendon):
        s = slice(int(adr[t]), int(adr[t] + nnz[t]))
        j[t, col[s]] = val[s]
    return j


def stable_timestep(mj: Any, model: Any, data: Any) -> Tuple[float, float]:
    """A timestep (s) for the explicit part of the dynamics, and the highest natural frequency
    ω_max (rad/s) it is based on.

    implicitfast integrates damping (joint damping, the servos' kv) implicitly, but joint
    stiffness and the servos' kp explicitly; semi-implicit Euler is stable for ω·dt < 2. ω_max²
    is the largest eigenvalue of M⁻¹K at the current state (``data`` evaluated), with M the
    joint-space inertia (``mj_fullM``) and K the joint stiffness plus ``Jᵀ·kp·J`` of every
    length-dependent tendon actuator (J the tendon's Jacobian). The step is ``0.5·2/ω_max``,
    at most 1 ms.
    """
    nv = model.nv
    m_full = np.zeros((nv, nv))
    mj.mj_fullM(model, data, m_full)
    k = np.zeros((nv, nv))
    for j in range(model.njnt):
        adr = int(model.jnt_dofadr[j])
        n = {int(mj.mjtJoint.mjJNT_BALL): 3, int(mj.mjtJoint.mjJNT_FREE): 6}.get(int(model.jnt_type[j]), 1)
        k[range(adr, adr + n), range(adr, adr + n)] += float(model.jnt_stiffness[j])
    if model.ntendon:
        jt = _dense_tendon_jacobian(model, data)
        trn = int(mj.mjtTrn.mjTRN_TENDON)
        for a in range(model.nu):
            if int(model.actuator_trntype[a]) != trn:
                continue
            if int(model.actuator_biastype[a]) != int(mj.mjtBias.mjBIAS_AFFINE):
                continue
            kp = -float(model.actuator_biasprm[a, 1]) * float(model.actuator_gear[a, 0]) ** 2
            row = jt[int(model.actuator_trnid[a, 0])]
            k += max(kp, 0.0) * np.outer(row, row)
    chol = np.linalg.cholesky(m_full)
    x = np.linalg.solve(chol, k)
    sym = np.linalg.solve(chol, x.T)  # L⁻¹·K·L⁻ᵀ: the eigenvalues of M⁻¹K
    w2 = float(np.max(np.linalg.eigvalsh(0.5 * (sym + sym.T)), initial=0.0))
    omega = math.sqrt(max(w2, 0.0))
    dt = _MAX_TIMESTEP if omega == 0.0 else min(_MAX_TIMESTEP, _SAFETY * 2.0 / omega)
    return dt, omega
