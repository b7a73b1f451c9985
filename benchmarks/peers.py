"""Peer implementations for ``benchmarks/run.py``: Pinocchio, MuJoCo and JAX models of the robot.

Each builder returns an object with the per-call functions the benchmark times
(``forward(q)``, ``jacobian(q)`` → hybrid (6, 2m) [ṗ; ω] in base-frame components,
``dcm(q, v)`` → q̇ = J_p⁺ v with numpy's pinv) and is importable only when its library is
installed (``import_or_none``). Units are SI.

* :class:`PinRigid`: Pinocchio rigid chain of the same DOF, per segment a revolute Rz, a
  revolute Ry and a fixed translation ℓ along z. Not the PCC model: the speed reference.
* :class:`PinPCC`: Pinocchio chain that *is* the PCC model. Segment i is cut into ``links``
  sub-arcs of length ℓ/n; every sub-arc is represented exactly by Ry(δ/2)·Pz(d)·Ry(δ/2)
  (δ = κℓ/n, chord d = (ℓ/n)·sinc(δ/2)), between Rz(φ) and Rz(−φ) at the segment's ends:
  2n + 3 joints per segment. The joint values are tied to q by the joint map
  θ(q) and the tip Jacobian is the chain rule J_q = J_θ·∂θ/∂q, with ∂θ/∂q updated per call
  (only the chords depend non-linearly on κ). Exact for any n (≈1e-15 against tdcr).
* :class:`MujocoRigid`: MuJoCo rigid chain of the same DOF (hinge z + hinge y per body, bodies
  ℓ apart, a site at the tip). The Jacobian is ``mj_kinematics`` + ``mj_comPos`` +
  ``mj_jacSite``: ``mj_jac*`` reads ``cdof`` and ``subtree_com``, which ``mj_comPos`` computes;
  with ``mj_kinematics`` alone the Jacobian is wrong (checked in ``run.py``).
* :class:`JaxPCC`: the numpy model of ``numpy_pcc.py`` run under ``jax.numpy`` (float64),
  ``jax.jit`` per call and ``jax.jit(jax.vmap(·))`` for batches.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, Optional

import numpy as np
import numpy_pcc

__all__ = ["JaxPCC", "MujocoRigid", "PinPCC", "PinRigid", "import_or_none"]


def import_or_none(name: str) -> Optional[Any]:
    try:
        return importlib.import_module(name)
    except Exception:
        return None


def _dsinc(x: float) -> float:
    """d/dx sin(x)/x = (x cos x − sin x)/x², series below |x| = 0.25."""
    if abs(x) < 0.25:
        x2 = x * x
        return x * (-1.0 / 3.0 + x2 * (1.0 / 30.0 - x2 * (1.0 / 840.0 - x2 * (1.0 / 45360.0 - x2 / 3991680.0))))
    return (x * math.cos(x) - math.sin(x)) / (x * x)


# ----------------------------------------------------------------------------------------------
# Pinocchio
# ----------------------------------------------------------------------------------------------
class PinRigid:
    """Rigid Rz–Ry–translation chain, 2 DOF per segment (not PCC: the speed reference)."""

    def __init__(self, lengths):
        import pinocchio as pin

        self.pin = pin
        model = pin.Model()
        parent = 0
        placement = pin.SE3.Identity()
        for i, ell in enumerate(lengths):
            parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"rz{i}")
            parent = model.addJoint(parent, pin.JointModelRY(), pin.SE3.Identity(), f"ry{i}")
            placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, float(ell)]))
        self.tip = model.addFrame(pin.Frame("tip", parent, placement, pin.FrameType.OP_FRAME))
        self.model, self.data = model, model.createData()
        self.nv = model.nv

    def forward(self, q):
        """All joint placements (data.oMi) and the tip frame."""
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, self.tip)
        return self.data.oMf[self.tip]

    def jacobian(self, q):
        return self.pin.computeFrameJacobian(self.model, self.data, q, self.tip, self.pin.LOCAL_WORLD_ALIGNED)

    def dcm(self, q, v):
        jp = self.pin.computeFrameJacobian(self.model, self.data, q, self.tip, self.pin.LOCAL_WORLD_ALIGNED)[:3]
        return np.linalg.pinv(jp) @ v


class PinPCC:
    """The exact PCC model as a Pinocchio chain of ``links`` sub-arcs per segment (see module doc)."""

    def __init__(self, lengths, links: int = 10):
        import pinocchio as pin

        if links < 1:
            raise ValueError("links: must be >= 1")
        self.pin = pin
        self.ell = np.asarray(lengths, dtype=np.float64)
        self.links = n = int(links)
        m = self.ell.size
        model = pin.Model()
        parent = 0
        ident = pin.SE3.Identity()
        per = 2 * n + 3
        # joint map θ = A·q + chord terms; ∂θ/∂q = C (nv × 2m)
        nv = per * m
        a = np.zeros((nv, 2 * m))
        self._chord_rows = []  # (row indices of the prismatic joints, segment)
        j = 0
        for i, ell in enumerate(self.ell):
            h = ell / n
            parent = model.addJoint(parent, pin.JointModelRZ(), ident, f"s{i}_rz0")
            a[j, 2 * i + 1] = 1.0
            j += 1
            parent = model.addJoint(parent, pin.JointModelRY(), ident, f"s{i}_ry0")
            a[j, 2 * i] = 0.5 * h
            j += 1
            rows = []
            for k in range(n):
                parent = model.addJoint(parent, pin.JointModelPZ(), ident, f"s{i}_pz{k}")
                rows.append(j)
                j += 1
                parent = model.addJoint(parent, pin.JointModelRY(), ident, f"s{i}_ry{k + 1}")
                a[j, 2 * i] = h if k < n - 1 else 0.5 * h
                j += 1
            parent = model.addJoint(parent, pin.JointModelRZ(), ident, f"s{i}_rz1")
            a[j, 2 * i + 1] = -1.0
            j += 1
            self._chord_rows.append(np.array(rows))
        assert j == nv == model.nv
        self.tip = model.addFrame(pin.Frame("tip", parent, ident, pin.FrameType.OP_FRAME))
        self.model, self.data = model, model.createData()
        self.nv = nv
        self._a = a
        self._c = a.copy()
        # vectorised chord rows: all prismatic joints, with their segment index
        self._pz = np.concatenate(self._chord_rows)
        self._pz_seg = np.repeat(np.arange(m), n)
        self._h = self.ell / n

    def joints(self, q):
        """θ(q): the joint values of the chain."""
        q = np.asarray(q, dtype=np.float64)
        theta = self._a @ q
        kappa = q[0::2]
        x = 0.5 * kappa * self._h  # half bend of a sub-arc
        theta[self._pz] = (self._h * np.sinc(x / math.pi))[self._pz_seg]
        return theta

    def chain_rule(self, q):
        """∂θ/∂q (nv × 2m) at q."""
        kappa = np.asarray(q, dtype=np.float64)[0::2]
        c = self._c
        for i, rows in enumerate(self._chord_rows):
            h = self._h[i]
            c[rows, 2 * i] = h * 0.5 * h * _dsinc(0.5 * kappa[i] * h)
        return c

    def forward(self, q):
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, self.joints(q))
        pin.updateFramePlacement(self.model, self.data, self.tip)
        return self.data.oMf[self.tip]

    def jacobian(self, q, reference=None):
        pin = self.pin
        ref = pin.LOCAL_WORLD_ALIGNED if reference is None else reference
        jt = pin.computeFrameJacobian(self.model, self.data, self.joints(q), self.tip, ref)
        return jt @ self.chain_rule(q)

    def dcm(self, q, v):
        jp = self.jacobian(q)[:3]
        return np.linalg.pinv(jp) @ v


# ----------------------------------------------------------------------------------------------
# MuJoCo
# ----------------------------------------------------------------------------------------------
def _mjcf_rigid(lengths) -> str:
    body_open, body_close = [], []
    for i, ell in enumerate(lengths):
        pos = "0 0 0" if i == 0 else f"0 0 {lengths[i - 1]!r}"
        body_open.append(
            f'<body name="b{i}" pos="{pos}">'
            f'<joint name="z{i}" type="hinge" axis="0 0 1"/>'
            f'<joint name="y{i}" type="hinge" axis="0 1 0"/>'
            f'<geom type="capsule" fromto="0 0 0 0 0 {ell!r}" size="0.005" mass="0.01"/>'
        )
        body_close.append("</body>")
    tip = f'<site name="tip" pos="0 0 {lengths[-1]!r}"/>'
    return (
        '<mujoco model="rigid_chain"><option gravity="0 0 0"/><worldbody>'
        + "".join(body_open)
        + tip
        + "".join(body_close)
        + "</worldbody></mujoco>"
    )


class MujocoRigid:
    """Rigid chain, hinge z + hinge y per body: ``mj_kinematics`` + ``mj_comPos`` + ``mj_jacSite``."""

    def __init__(self, lengths):
        import mujoco

        self.mj = mujoco
        lengths = [float(x) for x in lengths]
        self.model = mujoco.MjModel.from_xml_string(_mjcf_rigid(lengths))
        self.data = mujoco.MjData(self.model)
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "tip")
        self.nv = self.model.nv
        self.jacp = np.zeros((3, self.nv))
        self.jacr = np.zeros((3, self.nv))

    def forward(self, q):
        self.data.qpos[:] = q
        self.mj.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site]

    def jacobian(self, q):
        mj, m, d = self.mj, self.model, self.data
        d.qpos[:] = q
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_jacSite(m, d, self.jacp, self.jacr, self.site)
        return np.concatenate([self.jacp, self.jacr])

    def jacobian_kinematics_only(self, q):
        """The Jacobian without ``mj_comPos`` (wrong; for the check in run.py)."""
        mj, m = self.mj, self.model
        d = mj.MjData(m)
        d.qpos[:] = q
        mj.mj_kinematics(m, d)
        mj.mj_jacSite(m, d, self.jacp, self.jacr, self.site)
        return np.concatenate([self.jacp, self.jacr])

    def dcm(self, q, v):
        mj, m, d = self.mj, self.model, self.data
        d.qpos[:] = q
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_jacSite(m, d, self.jacp, None, self.site)
        return np.linalg.pinv(self.jacp) @ v


# ----------------------------------------------------------------------------------------------
# JAX
# ----------------------------------------------------------------------------------------------
class JaxPCC:
    """``numpy_pcc`` under ``jax.numpy`` in float64: jit per call, jit(vmap) for a batch."""

    def __init__(self, lengths):
        import jax

        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp

        self.jax, self.jnp = jax, jnp
        ell = np.asarray(lengths, dtype=np.float64)

        def fwd(q):
            return numpy_pcc.forward(ell, q, "torsion_free", jnp)

        def jac(q):
            return numpy_pcc.jacobian(ell, q, "hybrid", "torsion_free", jnp)

        def dcm(q, v):
            jp = numpy_pcc.jacobian(ell, q, "hybrid", "torsion_free", jnp)[:3]
            return jnp.linalg.pinv(jp) @ v

        self._forward = jax.jit(fwd)
        self._jacobian = jax.jit(jac)
        self._dcm = jax.jit(dcm)
        self._jacobian_batch = jax.jit(jax.vmap(jac))

    def forward(self, q):
        return self._forward(q).block_until_ready()

    def jacobian(self, q):
        return self._jacobian(q).block_until_ready()

    def dcm(self, q, v):
        return self._dcm(q, v).block_until_ready()

    def jacobian_batch(self, qs):
        return self._jacobian_batch(qs).block_until_ready()

    def device_put(self, a):
        return self.jax.device_put(self.jnp.asarray(a))
