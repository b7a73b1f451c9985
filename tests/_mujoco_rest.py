"""MuJoCo's equilibrium of a ``to_mjcf`` chain found independently of tdcr's solvers: a heavily
damped simulation in which the load (tensions, gravity, a tip wrench on the end disk) is ramped
up from zero and then held until the chain comes to rest, then Newton's method on MuJoCo's own
generalised forces (the wrench mapped by ``mj_applyFT`` at the end disk's centre of mass, as
MuJoCo applies ``xfrc_applied``) to polish the rest state. SI units."""

from __future__ import annotations

import re
from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Rest:
    """The polished rest state: ``at_rest`` (the simulation came to rest), ``residual``
    (‖f‖∞ of MuJoCo's forces after polishing, N·m), ``disk_positions`` ((1 + Σn, 3), m,
    base disk first) and ``bends`` (per segment, the angle between the z axes of its base
    and end disks, rad)."""

    at_rest: bool
    residual: float
    disk_positions: np.ndarray
    bends: np.ndarray


def _forces(model, data, qpos, force, moment):
    end = model.nbody - 1
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    applied = np.zeros(model.nv)
    mujoco.mj_applyFT(model, data, force, moment, data.xipos[end].copy(), end, applied)
    return data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias + applied


def universal_joints(xml):
    """``to_mjcf``'s model with every ball joint replaced by a hinge pair about the disk's x
    then y axis (a universal joint) of the ball joint's stiffness and damping, at its anchor:
    the layout of :func:`tdcr.statics.hinge_joints` (``"universal"``)."""

    def pair(m):
        name, pos, damping, k = m.groups()
        return "".join(
            f'<joint name="{name}_{a}" type="hinge" axis="{axis}" pos="{pos}" damping="{damping}" stiffness="{k}"/>'
            for a, axis in (("x", "1 0 0"), ("y", "0 1 0"))
        )

    pattern = r'<joint name="([^"]+)" type="ball" pos="([^"]+)" damping="([^"]+)" armature="0" stiffness="(\S+) 0 0"/>'
    out, count = re.subn(pattern, pair, xml)
    assert count > 0, "no ball joint found"
    return out


def damped_rest(
    robot, n, tensions, *, force=(0, 0, 0), moment=(0, 0, 0), gravity=(0, 0, 0), mass=1e-3, ramp=1.0, universal=False
):
    """The rest state of ``robot.to_mjcf(disks_per_segment=n, disk_mass=mass)`` (with hinge
    pairs for its ball joints if ``universal``, :func:`universal_joints`) under the load,
    ramped linearly over ``ramp`` seconds of simulated time, then held (at most 8 s)."""
    xml = robot.to_mjcf(disks_per_segment=n, disk_mass=mass)
    model = mujoco.MjModel.from_xml_string(universal_joints(xml) if universal else xml)
    data = mujoco.MjData(model)
    end = model.nbody - 1
    force, moment = np.asarray(force, float), np.asarray(moment, float)
    gravity, tensions = np.asarray(gravity, float), np.asarray(tensions, float)
    dt = 1e-3
    model.opt.timestep = dt
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    # armature slows the chain's modes to ~50 ms, damping twice critical
    k = float(model.jnt_stiffness[0])
    model.dof_armature[:] = k * (dt / 0.05) ** 2
    model.dof_damping[:] = 4.0 * np.sqrt(k * model.dof_armature[0])
    at_rest = False
    while data.time < 8.0:
        lam = min(1.0, data.time / ramp)
        data.ctrl[:] = lam * tensions
        model.opt.gravity[:] = lam * gravity
        data.xfrc_applied[end, :3] = lam * force
        data.xfrc_applied[end, 3:] = lam * moment
        mujoco.mj_step(model, data, 50)
        if lam >= 1.0 and np.max(np.abs(data.qvel)) < 1e-8:
            at_rest = True
            break
    # polish: Newton on MuJoCo's forces with the wrench mapped explicitly
    data.xfrc_applied[:] = 0.0
    model.opt.gravity[:] = gravity
    data.ctrl[:] = tensions
    qpos = data.qpos.copy()
    eps = 1e-7
    for _ in range(10):
        r = _forces(model, data, qpos, force, moment)
        if np.max(np.abs(r)) < 1e-14:
            break
        jac = np.zeros((model.nv, model.nv))
        for i in range(model.nv):
            dq = np.zeros(model.nv)
            dq[i] = eps
            qp, qm = qpos.copy(), qpos.copy()
            mujoco.mj_integratePos(model, qp, dq, 1.0)
            mujoco.mj_integratePos(model, qm, -dq, 1.0)
            jac[:, i] = (_forces(model, data, qp, force, moment) - _forces(model, data, qm, force, moment)) / (2 * eps)
        mujoco.mj_integratePos(model, qpos, np.linalg.solve(jac, -r), 1.0)
    residual = float(np.max(np.abs(_forces(model, data, qpos, force, moment))))
    pos = np.array(data.xpos[1:])
    zs = np.array(data.xmat[1:]).reshape(-1, 3, 3)[:, :, 2]
    ends = np.concatenate([[0], np.cumsum([n] * robot.n_segments)])
    bends = np.array([np.arccos(np.clip(zs[a] @ zs[b], -1.0, 1.0)) for a, b in zip(ends[:-1], ends[1:])])
    return Rest(at_rest=at_rest, residual=residual, disk_positions=pos, bends=bends)
