"""Compare tdcr against a MuJoCo disk-chain model of the same robot (the ``tdcr[mujoco]`` extra).

The model is written by :func:`tdcr.mjcf.to_mjcf` (see there for the model and the element
names). This module needs the MuJoCo Python bindings, ``mujoco>=4,<5``, and imports them only
when a function needs them; without them it raises ``ImportError`` telling you to
``pip install 'tdcr[mujoco]'``.

* :func:`solve_equilibrium`: MuJoCo's static equilibrium,
  ``qfrc_actuator + qfrc_passive − qfrc_bias = 0`` at ``qvel = 0``, by Newton's method with a
  coloured finite-difference Jacobian, falling back to a damped simulation to rest. Results are
  accepted only when ``‖f‖∞`` is tiny, the equilibrium is stable and MuJoCo raised no warning.
* :class:`MujocoChain`: a compiled model of a robot, for repeated, warm-started comparisons.
* :func:`compare`: one comparison, returned as a frozen :class:`ComparisonReport`.
* :func:`plot_comparison`: overlay of the tdcr backbone and the MuJoCo disks (matplotlib).

Frames. MuJoCo disks are physical, torsion-free frames. For a robot in the paper convention
(ERRATA E17), the configuration q = [κ_i, φ_i] is mapped to the physical bending directions
ψ_i = φ_1 + … + φ_i before it drives MuJoCo, and recovered configurations are mapped back; the
paper frames then differ from the disks by the roll Rz(ψ_m), which shows as tip rotation error.

Units are SI: m, 1/m, rad, N, N·m, s.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._validate import boolean, integer, real_array, real_scalar
from .mjcf import DEFAULT_BENDING_STIFFNESS, _per_segment, disk_counts, to_mjcf

__all__ = [
    "EquilibriumResult",
    "ComparisonReport",
    "MujocoChain",
    "solve_equilibrium",
    "compare",
    "plot_comparison",
    "import_mujoco",
]

_INSTALL_HINT = "pip install 'tdcr[mujoco]'"


def import_mujoco() -> Any:
    """Imports and returns the :mod:`mujoco` module, checking that it is version 4.x.

    Raises:
        ImportError: mujoco is missing or not ``>=4,<5``; the message says how to install it.
    """
    try:
        import mujoco  # noqa: PLC0415 (lazy on purpose)
    except ImportError as exc:  # pragma: no cover - exercised by monkeypatching in tests
        raise ImportError(
            "tdcr.mujoco needs the MuJoCo Python bindings (mujoco>=4,<5), which are not "
            f"installed: {_INSTALL_HINT}"
        ) from exc
    version = getattr(mujoco, "__version__", "0")
    try:
        major = int(str(version).split(".")[0])
    except ValueError:
        major = -1
    if major != 4:
        raise ImportError(
            f"tdcr.mujoco needs mujoco>=4,<5, found mujoco {version}: {_INSTALL_HINT}"
        )
    return mujoco


def _readonly(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=np.float64, copy=True)
    arr.setflags(write=False)
    return arr


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π)."""
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _rotation_angle(ra: np.ndarray, rb: np.ndarray) -> float:
    """Angle (rad) of the rotation raᵀ·rb, accurate near 0 and π."""
    r = ra.T @ rb
    s = 0.5 * math.sqrt(
        (r[2, 1] - r[1, 2]) ** 2 + (r[0, 2] - r[2, 0]) ** 2 + (r[1, 0] - r[0, 1]) ** 2
    )
    c = 0.5 * (np.trace(r) - 1.0)
    return float(math.atan2(s, c))


# --------------------------------------------------------------------------------------------
# Equilibrium solver
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EquilibriumResult:
    """Outcome of :func:`solve_equilibrium`.

    Attributes:
        converged: True only if ``residual ≤ tolerance``, the equilibrium is stable
            (``min_stiffness > 0``) and MuJoCo raised no warning during the solve.
        reason: why it converged or not, in words.
        method: ``"newton"``, ``"simulation+newton"``, or ``"none"`` (rejected up front).
        residual: ‖qfrc_actuator + qfrc_passive − qfrc_bias‖∞ at qvel = 0 (N·m) at ``qpos``.
        tolerance: the acceptance threshold on ``residual`` (N·m).
        iterations: Newton iterations, all phases.
        forward_calls: ``mj_forward`` calls made by the solver (simulation steps not counted).
        simulation_steps: ``mj_step`` calls of the fallback simulation.
        min_stiffness: smallest eigenvalue of the symmetrised stiffness −∂f/∂q (N·m/rad) at the
            final point; NaN if not computed. Negative: an unstable (buckling) equilibrium.
        warnings: names of MuJoCo warnings raised during the solve (e.g. ``"mjWARN_BADQACC"``;
            MuJoCo then resets mjData to qpos0, which is never accepted as converged).
        solve_time: wall time of the solve (s).
        qpos: the final qpos (read-only copy).
    """

    converged: bool
    reason: str
    method: str
    residual: float
    tolerance: float
    iterations: int
    forward_calls: int
    simulation_steps: int
    min_stiffness: float
    warnings: Tuple[str, ...]
    solve_time: float
    qpos: np.ndarray


class _Jac:
    """∂f/∂v of the statics: block-diagonal (one 3 × 3 block per ball joint) plus the low-rank
    servo coupling Jᵀ·diag(D)·J, or dense. Solves with the Woodbury identity, so no dense
    factorisation is needed in the coloured mode."""

    def __init__(self, *, blocks: Optional[np.ndarray] = None, dense: Optional[np.ndarray] = None,
                 coupling: Optional[Tuple[np.ndarray, np.ndarray]] = None) -> None:
        self.blocks, self.dense, self.coupling = blocks, dense, coupling

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        if self.dense is not None:
            return np.linalg.solve(self.dense, rhs)
        b = self.blocks
        nj = len(b)
        z = np.linalg.solve(b, rhs.reshape(nj, 3, 1)).reshape(-1)
        if self.coupling is None:
            return z
        jc, dc = self.coupling
        k = len(dc)
        y = np.linalg.solve(b, jc.T.reshape(nj, 3, k)).reshape(-1, k)  # B⁻¹Jᵀ
        cap = np.diag(1.0 / dc) + jc @ y
        return z - y @ np.linalg.solve(cap, jc @ z)

    def stiffness_bounds(self) -> Tuple[float, float]:
        """(smallest, largest |.|) eigenvalue of the symmetrised stiffness K = −(A + Aᵀ)/2.

        With a servo coupling (which adds Jᵀ·diag(−D)·J ⪰ 0 to K), the smallest eigenvalue of
        the block part is returned when positive: a lower bound, enough to prove stability;
        otherwise K is formed and its exact smallest eigenvalue is returned."""
        if self.dense is not None:
            ev = np.linalg.eigvalsh(-0.5 * (self.dense + self.dense.T))
            return float(ev.min()), float(np.abs(ev).max())
        kb = -0.5 * (self.blocks + np.swapaxes(self.blocks, 1, 2))
        ev = np.linalg.eigvalsh(kb)
        kmin, kmax = float(ev.min()), float(np.abs(ev).max())
        if self.coupling is None or kmin > 1e-6 * kmax:
            return kmin, kmax
        nv = 3 * len(kb)
        k = np.zeros((nv, nv))
        for j in range(len(kb)):
            k[3 * j:3 * j + 3, 3 * j:3 * j + 3] = kb[j]
        jc, dc = self.coupling
        k -= jc.T @ (dc[:, None] * jc)
        ev = np.linalg.eigvalsh(k)
        return float(ev.min()), float(np.abs(ev).max())

    def row_abs_sum(self) -> np.ndarray:
        """Σ_j |A_ij| (an upper bound of the stiffness felt by each coordinate)."""
        if self.dense is not None:
            return np.sum(np.abs(self.dense), axis=1)
        out = np.sum(np.abs(self.blocks), axis=2).reshape(-1)
        if self.coupling is not None:
            jc, dc = self.coupling
            out = out + np.abs(jc).T @ (np.abs(dc) * np.sum(np.abs(jc), axis=1))
        return out


class _Fail(Exception):
    """Internal: the solve cannot continue (reason in args[0])."""


class _Solver:
    """State shared by the Newton and simulation phases of one solve."""

    def __init__(self, mj: Any, model: Any, data: Any, *, rtol: float, atol: float, eps: float,
                 time_limit: float, jacobian: str) -> None:
        self.mj, self.m, self.d = mj, model, data
        self.rtol, self.atol, self.eps = rtol, atol, eps
        self.t0 = time.perf_counter()
        self.deadline = self.t0 + time_limit
        self.time_limit = time_limit
        self.nforward = 0
        self.iterations = 0
        self.nsteps = 0
        m = model
        self.nv = m.nv
        self.warn_names = [w for w in dir(mj.mjtWarning) if w.startswith("mjWARN_")]
        self.warn_ids = [int(getattr(mj.mjtWarning, w)) for w in self.warn_names]
        # MuJoCo zeroes these counters when it resets mjData, so a count taken before the solve
        # could hide a reset: start every solve from zero
        for i in self.warn_ids:
            data.warning[i].number = 0
        self.warn0 = self._warn_counts()
        # ball joints → 3 colours; any other joint type breaks the colouring
        jtype = np.asarray(m.jnt_type)
        all_ball = bool(np.all(jtype == int(mj.mjtJoint.mjJNT_BALL))) and m.njnt > 0
        self.dofadr = np.asarray(m.jnt_dofadr, dtype=np.int64)
        all_ball = all_ball and bool(np.array_equal(self.dofadr, 3 * np.arange(m.njnt)))
        all_ball = all_ball and m.nv == 3 * m.njnt
        gravity_on = bool(np.any(np.asarray(m.opt.gravity) != 0.0)) and not (
            int(m.opt.disableflags) & int(mj.mjtDisableBit.mjDSBL_GRAVITY)
        )
        if jacobian == "auto":
            jacobian = "coloured" if (all_ball and not gravity_on) else "dense"
        if jacobian == "coloured" and not all_ball:
            raise ValueError("jacobian: 'coloured' needs a model whose joints are all ball joints "
                             "with consecutive dofs")
        if jacobian not in ("coloured", "dense"):
            raise ValueError(f"jacobian: expected 'auto', 'coloured' or 'dense', got {jacobian!r}")
        self.jacobian = jacobian
        # tendon Jacobian layout (sparse, fixed at compile time since MuJoCo 3.6)
        nten = m.ntendon
        self.nten = nten
        if nten:
            rownnz = np.asarray(m.ten_J_rownnz, dtype=np.int64)
            rowadr = np.asarray(m.ten_J_rowadr, dtype=np.int64)
            idx = np.concatenate([rowadr[t] + np.arange(rownnz[t]) for t in range(nten)])
            self.tj_idx = idx
            self.tj_rows = np.repeat(np.arange(nten), rownnz)
            self.tj_cols = np.asarray(m.ten_J_colind, dtype=np.int64)[idx]
        # actuators on tendons: force → tendon-space force w_t = Σ gear·force, and ∂w/∂L
        trn_tendon = int(mj.mjtTrn.mjTRN_TENDON)
        self.act_ten = []  # (actuator id, tendon id, gear, dforce/dlength)
        for a in range(m.nu):
            if int(m.actuator_trntype[a]) != trn_tendon:
                continue
            gear = float(m.actuator_gear[a, 0])
            dfdl = 0.0
            if int(m.actuator_biastype[a]) == int(mj.mjtBias.mjBIAS_AFFINE):
                dfdl = float(m.actuator_biasprm[a, 1])
            self.act_ten.append((a, int(m.actuator_trnid[a, 0]), gear, dfdl))
        self.has_coupling = any(x[3] != 0.0 for x in self.act_ten)
        # length-dependent (servo) actuators: force = clamp(gain·ctrl + b0 + b1·length, lo, hi)
        sv = [x for x in self.act_ten if x[3] != 0.0]
        self.sv_act = np.array([x[0] for x in sv], dtype=np.int64)
        self.sv_ten = np.array([x[1] for x in sv], dtype=np.int64)
        self.sv_gear = np.array([x[2] for x in sv], dtype=np.float64)
        self.sv_b1 = np.array([x[3] for x in sv], dtype=np.float64)
        self.sv_gain = np.array([m.actuator_gainprm[a, 0] for a in self.sv_act], dtype=np.float64)
        self.sv_b0 = np.array([m.actuator_biasprm[a, 0] for a in self.sv_act], dtype=np.float64)
        lim = np.array([bool(m.actuator_forcelimited[a]) for a in self.sv_act], dtype=bool)
        rng = np.array([m.actuator_forcerange[a] for a in self.sv_act]).reshape(-1, 2)
        self.sv_lo = np.where(lim, rng[:, 0], -np.inf) if len(sv) else np.zeros(0)
        self.sv_hi = np.where(lim, rng[:, 1], np.inf) if len(sv) else np.zeros(0)
        # active set of the servos: None → MuJoCo's clamped forces; else the force of each
        # servo is held at this value, or follows its unclamped law where NaN ("taut")
        self.fixed: Optional[np.ndarray] = None
        other = m.nu - len(self.act_ten)
        if other and jacobian == "coloured":
            # non-tendon actuators: fall back to a dense Jacobian, which makes no assumption
            self.jacobian = "dense"

    # -- MuJoCo access ------------------------------------------------------------------------
    def _warn_counts(self) -> List[int]:
        return [int(self.d.warning[i].number) for i in self.warn_ids]

    def new_warnings(self) -> Tuple[str, ...]:
        now = self._warn_counts()
        return tuple(n for n, a, b in zip(self.warn_names, self.warn0, now) if b > a)

    def check_time(self, what: str, ahead: float = 0.0) -> None:
        """Raises _Fail if the deadline has passed, or would pass during the next ``ahead``
        seconds of work (an estimate of one indivisible unit, e.g. a simulation step)."""
        if time.perf_counter() + ahead > self.deadline:
            raise _Fail(f"time limit of {self.time_limit:g} s reached during {what}")

    def evaluate(self, qpos: np.ndarray) -> None:
        """Evaluates the forces at qpos, qvel = 0: the position stages that the statics need
        (kinematics, com, tendons, transmission), velocity stage (passive forces, bias) and
        actuation; the mass matrix and the constraint solve are skipped."""
        mj, m, d = self.mj, self.m, self.d
        d.qpos[:] = qpos
        d.qvel[:] = 0.0
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_tendon(m, d)
        mj.mj_transmission(m, d)
        mj.mj_fwdVelocity(m, d)
        mj.mj_fwdActuation(m, d)
        self.nforward += 1

    def _servo_raw(self) -> np.ndarray:
        """Unclamped servo forces gain·ctrl + b0 + b1·actuator_length (N)."""
        d = self.d
        return (self.sv_gain * np.asarray(d.ctrl)[self.sv_act] + self.sv_b0
                + self.sv_b1 * np.asarray(d.actuator_length)[self.sv_act])

    def _servo_delta(self) -> Optional[np.ndarray]:
        """Tendon-space force of the active set minus MuJoCo's, or None if they agree."""
        if self.fixed is None or not len(self.sv_act):
            return None
        raw = self._servo_raw()
        want = np.where(np.isnan(self.fixed), raw, self.fixed)
        dw = np.zeros(self.nten)
        np.add.at(dw, self.sv_ten,
                  self.sv_gear * (want - np.asarray(self.d.actuator_force)[self.sv_act]))
        return dw

    def _jt_dot(self, w: np.ndarray) -> np.ndarray:
        vals = np.asarray(self.d.ten_J)[self.tj_idx] * w[self.tj_rows]
        return np.bincount(self.tj_cols, weights=vals, minlength=self.nv)

    def force(self) -> np.ndarray:
        """f = qfrc_actuator + qfrc_passive − qfrc_bias at the evaluated point (with the servo
        forces of the active set, if one is imposed)."""
        d = self.d
        f = np.asarray(d.qfrc_actuator) + np.asarray(d.qfrc_passive) - np.asarray(d.qfrc_bias)
        dw = self._servo_delta()
        if dw is not None:
            f = f + self._jt_dot(dw)
        return f

    def scale(self) -> float:
        d = self.d
        return float(max(np.max(np.abs(d.qfrc_actuator), initial=0.0),
                         np.max(np.abs(d.qfrc_passive), initial=0.0),
                         np.max(np.abs(d.qfrc_bias), initial=0.0)))

    def tolerance(self) -> float:
        return self.atol + self.rtol * self.scale()

    def _mujoco_weights(self) -> np.ndarray:
        w = np.zeros(self.nten)
        f = np.asarray(self.d.actuator_force)
        for a, t, gear, _ in self.act_ten:
            w[t] += gear * f[a]
        return w

    def tendon_weights(self) -> np.ndarray:
        """Tendon-space forces w (N) consistent with :meth:`force`."""
        w = self._mujoco_weights()
        dw = self._servo_delta()
        return w if dw is None else w + dw

    def tendon_jacobian(self) -> np.ndarray:
        jt = np.zeros((self.nten, self.nv))
        if self.nten:
            jt[self.tj_rows, self.tj_cols] = np.asarray(self.d.ten_J)[self.tj_idx]
        return jt

    def frozen_force(self, w0: np.ndarray) -> np.ndarray:
        """f with the tendon forces held at w0: passive − bias + ten_Jᵀ·w0 (+ other actuators).
        Equal to :meth:`force` for motors, whose force does not depend on the pose."""
        d = self.d
        f = np.asarray(d.qfrc_actuator) + np.asarray(d.qfrc_passive) - np.asarray(d.qfrc_bias)
        if self.nten and self.has_coupling:
            f = f + self._jt_dot(w0 - self._mujoco_weights())
        return f

    def classify(self, raw: np.ndarray) -> np.ndarray:
        """Active set of the servos for unclamped forces raw: NaN (taut, the kink at zero force
        included), or the bound the force is clamped to (0 for a slack pull-only tendon)."""
        kink = 1e-12 * np.abs(self.sv_b1) * np.maximum(
            np.abs(np.asarray(self.d.actuator_length)[self.sv_act]), 1.0)
        out = np.full(len(raw), np.nan)
        out = np.where(raw < self.sv_lo, self.sv_lo, out)
        out = np.where(raw > self.sv_hi + kink, self.sv_hi, out)
        return out

    def coupling(self, all_active: bool = False) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """(J, D) with J the rows of ten_J and D = ∂w/∂L of the taut servos: their coupling is
        Jᵀ·diag(D)·J (their force kp·(ctrl − L) depends on
        the length; a clamped one does not). Without an imposed active set, the servos are
        classified by :meth:`classify`; ``all_active`` counts every servo (an upper bound of
        the stiffness, for the simulation)."""
        if not self.has_coupling:
            return None
        if all_active:
            taut = np.ones(len(self.sv_act), dtype=bool)
        elif self.fixed is not None:
            taut = np.isnan(self.fixed)
        else:
            taut = np.isnan(self.classify(self._servo_raw()))
        diag = np.zeros(self.nten)
        np.add.at(diag, self.sv_ten[taut], (self.sv_gear ** 2 * self.sv_b1)[taut])
        rows = np.nonzero(diag)[0]
        if not len(rows):
            return None
        return self.tendon_jacobian()[rows], diag[rows]

    # -- Jacobian -----------------------------------------------------------------------------
    def jacobian_at(self, qpos: np.ndarray, *, evaluated: bool = False,
                    all_active: bool = False) -> "_Jac":
        """∂f/∂v at qpos by finite differences with the tendon forces frozen, plus the servo
        coupling. ``evaluated``: mjData already holds qpos. Leaves mjData at the last perturbed
        point."""
        mj, m = self.mj, self.m
        eps = self.eps
        if not evaluated:
            self.evaluate(qpos)
        w0 = self.tendon_weights()
        f0 = self.force()
        coup = self.coupling(all_active)
        nv = self.nv
        if self.jacobian == "coloured":
            nj = m.njnt
            blocks = np.empty((nj, 3, 3))
            for c in range(3):
                self.check_time("the finite-difference Jacobian")
                dv = np.zeros(nv)
                dv[self.dofadr + c] = eps
                qp = qpos.copy()
                mj.mj_integratePos(m, qp, dv, 1.0)
                self.evaluate(qp)
                col = (self.frozen_force(w0) - f0) / eps
                blocks[:, :, c] = col.reshape(nj, 3)
            return _Jac(blocks=blocks, coupling=coup)
        a = np.empty((nv, nv))
        for c in range(nv):
            # one column costs one evaluation: check the deadline before each (a clock read is
            # negligible next to it), so a large chain overshoots the limit by one evaluation
            self.check_time("the finite-difference Jacobian")
            dv = np.zeros(nv)
            dv[c] = eps
            qp = qpos.copy()
            mj.mj_integratePos(m, qp, dv, 1.0)
            self.evaluate(qp)
            a[:, c] = (self.frozen_force(w0) - f0) / eps
        if coup is not None:
            jc, dc = coup
            a = a + jc.T @ (dc[:, None] * jc)
        return _Jac(dense=a)

    # -- Newton -------------------------------------------------------------------------------
    def newton(self, qpos: np.ndarray, max_iter: int, max_step: float,
               stability: bool = True) -> Tuple[bool, np.ndarray, str, float]:
        """Newton's method from qpos. Returns (converged, qpos, reason, min_stiffness).
        Without ``stability`` a point with a small residual is accepted unchecked."""
        mj, m = self.mj, self.m
        q = np.array(qpos, dtype=np.float64)
        self.evaluate(q)
        f = self.force()
        if not np.all(np.isfinite(f)):
            return False, q, "non-finite generalized force at the initial pose", math.nan
        jac: Optional[_Jac] = None
        last_step = math.inf
        for it in range(max_iter + 1):
            self.check_time("Newton's method")
            tol = self.tolerance()
            r = float(np.max(np.abs(f), initial=0.0))
            if r <= tol and not stability:
                return True, q, f"‖f‖∞ = {r:.2e} ≤ {tol:.2e} N·m", math.nan
            if r <= tol:
                if jac is None or last_step > 1e-3:
                    jac = self.jacobian_at(q, evaluated=True)
                    last_step = 0.0
                kmin, kmax = jac.stiffness_bounds()
                if last_step > 0.0 and kmin < 1e-2 * kmax:
                    # close to the stability margin: re-take the Jacobian at the solution
                    self.evaluate(q)
                    jac = self.jacobian_at(q, evaluated=True)
                    kmin, kmax = jac.stiffness_bounds()
                if not kmin > 1e-6 * max(kmax, 1e-300):
                    return (False, q,
                            f"unstable equilibrium: the stiffness −∂f/∂q has eigenvalue "
                            f"{kmin:.3e} N·m/rad ≤ 0 (largest {kmax:.3e}); the chain buckles "
                            f"under this actuation", kmin)
                return True, q, f"Newton converged in {it} iterations (‖f‖∞ = {r:.2e} ≤ {tol:.2e} N·m)", kmin
            if it == max_iter:
                break
            self.iterations += 1
            jac = self.jacobian_at(q, evaluated=True)
            try:
                dv = jac.solve(-f)
            except np.linalg.LinAlgError:
                return False, q, "singular stiffness matrix in Newton's method", math.nan
            if not np.all(np.isfinite(dv)):
                return False, q, "non-finite Newton step (singular stiffness)", math.nan
            # limit the rotation of any joint per iteration
            big = float(np.max(np.abs(dv)))
            if big > max_step:
                dv *= max_step / big
            # backtracking on ‖f‖₂
            n0 = float(np.linalg.norm(f))
            alpha = 1.0
            accepted = False
            for _ in range(12):
                self.check_time("Newton's line search")
                qt = q.copy()
                mj.mj_integratePos(m, qt, alpha * dv, 1.0)
                self.evaluate(qt)
                ft = self.force()
                if np.all(np.isfinite(ft)) and float(np.linalg.norm(ft)) < (1.0 - 1e-4 * alpha) * n0:
                    accepted = True
                    break
                alpha *= 0.5
            if not accepted:
                self.evaluate(q)
                return False, q, f"Newton's line search failed at ‖f‖∞ = {r:.3e} N·m", math.nan
            q, f = qt, ft
            last_step = alpha * float(np.max(np.abs(dv)))
        r = float(np.max(np.abs(f), initial=0.0))
        return False, q, f"Newton did not converge in {max_iter} iterations (‖f‖∞ = {r:.3e} N·m)", math.nan

    def solve_newton(self, qpos: np.ndarray, max_iter: int, max_step: float) -> Tuple[bool, np.ndarray, str, float]:
        """Newton's method; with servos, inside an active-set loop over their clamping.

        Each round solves the smooth problem with the servo states fixed (taut, slack or
        saturated), then re-classifies them by their unclamped force; it stops when the states
        are consistent, where the smooth and MuJoCo's clamped forces agree."""
        if not self.has_coupling:
            return self.newton(qpos, max_iter, max_step)
        q = np.array(qpos, dtype=np.float64)
        self.evaluate(q)
        # start with every pulling servo taut, even one that is saturated here: the linear
        # spring keeps the first solve smooth and near the solution
        raw = self._servo_raw()
        self.fixed = np.where(raw > self.sv_hi + 1e-12 * np.abs(self.sv_b1), self.sv_hi, np.nan)
        limit = 3 * len(self.sv_act) + 5
        rounds = 0
        try:
            for rounds in range(1, limit + 1):
                ok, q, why, kmin = self.newton(q, max_iter, max_step, stability=False)
                if not ok:
                    return ok, q, why, kmin
                self.evaluate(q)
                raw = self._servo_raw()
                tol = 1e-9 * (1.0 + float(np.max(np.abs(raw), initial=0.0)))
                taut = np.isnan(self.fixed)
                held = np.nan_to_num(self.fixed)
                # violation of each servo's state; flip only the worst one per round
                viol = np.where(
                    taut, np.maximum(raw - self.sv_hi, self.sv_lo - raw),
                    np.where(held >= self.sv_hi, self.sv_hi - raw,  # slack/at hi: should pull
                             raw - self.sv_lo))                     # at lo: should relax
                worst = int(np.argmax(viol)) if len(viol) else 0
                if not len(viol) or viol[worst] <= tol:
                    break
                if taut[worst]:
                    self.fixed[worst] = self.sv_hi[worst] if raw[worst] > self.sv_hi[worst] else self.sv_lo[worst]
                else:
                    self.fixed[worst] = np.nan
            else:
                return False, q, f"the servo active set did not settle in {limit} rounds", math.nan
        finally:
            self.fixed = None
        ok, q, why, kmin = self.newton(q, max_iter, max_step)
        if ok:
            why = (f"Newton converged ({self.iterations} iterations, {rounds} rounds over the "
                   f"servos' slack/taut states; final {why.split('(', 1)[-1].rstrip(')')})")
        return ok, q, why, kmin

    # -- damped simulation --------------------------------------------------------------------
    def simulate(self, qpos: np.ndarray, *, max_steps: int, tune: bool) -> Tuple[np.ndarray, str]:
        """Damped simulation from qpos at rest until it comes to rest. Returns (qpos, note).
        Raises _Fail on a MuJoCo warning/reset, non-finite state, or limits."""
        mj, m, d = self.mj, self.m, self.d
        saved = (np.array(m.dof_damping), np.array(m.dof_armature), float(m.opt.timestep),
                 int(m.opt.integrator))
        try:
            if tune:
                jac = self.jacobian_at(np.asarray(qpos, dtype=np.float64), all_active=True)
                stiff = np.maximum(jac.row_abs_sum(), 1e-12)
                dt = 1e-3
                d.qpos[:] = qpos
                d.qvel[:] = 0.0
                mj.mj_forward(m, d)
                full = np.zeros((m.nv, m.nv))
                mj.mj_fullM(m, d, full)
                arm = np.maximum(stiff * (dt / 0.2) ** 2 - np.diag(full), 0.0)
                m.dof_armature[:] = saved[1] + arm
                m.dof_damping[:] = 2.0 * np.sqrt(stiff * (np.diag(full) + arm))
                m.opt.timestep = dt
                m.opt.integrator = int(mj.mjtIntegrator.mjINT_IMPLICITFAST)
            d.qpos[:] = qpos
            d.qvel[:] = 0.0
            d.time = 0.0
            t_fwd = time.perf_counter()
            mj.mj_forward(m, d)
            # steps are taken in chunks of up to 50 between checks (warnings, rest, deadline);
            # the chunk shrinks to what fits in a short window before the deadline at the
            # measured cost of a step, and no step is started that would end after the
            # deadline, so a large chain (tens of ms per step) keeps to the time limit instead
            # of overshooting it by 50 steps
            chunk = 50
            # s per step: estimated from the mj_forward above (a step is one forward pass and
            # the integration), then measured on every chunk
            step_cost = 1.5 * (time.perf_counter() - t_fwd)
            t_prev = 0.0
            vtol = 1e-7
            while self.nsteps < max_steps:
                self.check_time("the damped simulation", ahead=step_cost)
                window = min(0.01, 0.25 * self.time_limit, self.deadline - time.perf_counter())
                n = max(1, min(chunk, int(window / max(step_cost, 1e-9))))
                n = min(n, max_steps - self.nsteps)
                t_step = time.perf_counter()
                mj.mj_step(m, d, n)
                step_cost = (time.perf_counter() - t_step) / n
                self.nsteps += n
                warned = self.new_warnings()
                if warned:
                    raise _Fail(
                        f"MuJoCo raised {', '.join(warned)} during the damped simulation: it reset "
                        f"mjData to qpos0 at rest, which is not an equilibrium of this actuation "
                        f"(false rest detected and rejected)")
                if d.time < t_prev:
                    raise _Fail("mjData was reset during the damped simulation (time went back)")
                t_prev = float(d.time)
                if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
                    raise _Fail("non-finite state in the damped simulation")
                if float(np.max(np.abs(d.qvel), initial=0.0)) < vtol:
                    return np.array(d.qpos), f"came to rest after {self.nsteps} steps"
            raise _Fail(f"the damped simulation did not come to rest in {max_steps} steps")
        finally:
            m.dof_damping[:] = saved[0]
            m.dof_armature[:] = saved[1]
            m.opt.timestep = saved[2]
            m.opt.integrator = saved[3]


def _control_problem(mj: Any, model: Any, data: Any) -> Optional[str]:
    """Why ``data.ctrl`` is not a usable input, naming the first bad control, or None.

    Refused: NaN, ±inf and |ctrl| > mjMAXVAL (MuJoCo raises mjWARN_BADCTRL and ignores the
    controls, or clamps ±inf of a limited actuator silently), and, unless the model disables
    clamping (``mjDSBL_CLAMPCTRL``), a control outside the ``ctrlrange`` of a ``ctrllimited``
    actuator, which MuJoCo clamps without a warning (ctrl = −5 N on a pull-only motor would
    "converge" at 0 N)."""
    u = np.asarray(data.ctrl, dtype=np.float64)
    if not len(u):
        return None
    maxval = float(getattr(mj, "mjMAXVAL", 1e10))

    def label(i: int) -> str:
        name = mj.mj_id2name(model, mj.mjtObj.mjOBJ_ACTUATOR, i)
        return f"ctrl[{i}]" + (f" ({name})" if name else "")

    bad = np.nonzero(~np.isfinite(u) | (np.abs(np.nan_to_num(u, nan=0.0, posinf=np.inf)) > maxval))[0]
    if len(bad):
        i = int(bad[0])
        return (f"{label(i)} = {float(u[i])!r} is not a usable control (NaN, ±inf or beyond MuJoCo's "
                f"mjMAXVAL = {maxval:g}, which MuJoCo clamps or rejects with mjWARN_BADCTRL)")
    if int(model.opt.disableflags) & int(mj.mjtDisableBit.mjDSBL_CLAMPCTRL):
        return None
    limited = np.asarray(model.actuator_ctrllimited, dtype=bool)
    lo, hi = np.asarray(model.actuator_ctrlrange, dtype=np.float64).T
    out = limited & ((u < lo) | (u > hi))
    if np.any(out):
        i = int(np.nonzero(out)[0][0])
        return (f"{label(i)} = {u[i]:g} is outside its ctrlrange [{lo[i]:g}, {hi[i]:g}]: MuJoCo "
                f"would clamp it to {min(max(u[i], lo[i]), hi[i]):g} silently and solve another input")
    return None


def solve_equilibrium(
    model: Any,
    data: Any,
    qpos: Optional[np.ndarray] = None,
    *,
    method: str = "auto",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_iter: int = 50,
    max_step: float = 0.5,
    time_limit: float = 5.0,
    max_steps: int = 20000,
    tune_simulation: bool = True,
    eps: float = 1e-7,
    jacobian: str = "auto",
) -> EquilibriumResult:
    """Static equilibrium of a MuJoCo model at the controls already in ``data.ctrl``.

    Solves ``f(q) = qfrc_actuator + qfrc_passive − qfrc_bias = 0`` at ``qvel = 0``.

    * ``method="newton"``: Newton's method from ``qpos`` (default ``data.qpos``). The Jacobian
      ∂f/∂q is taken by finite differences with the tendon forces frozen, plus the exact
      coupling ``ten_Jᵀ·(∂w/∂L)·ten_J`` of length-dependent (servo) actuators. For a
      :func:`tdcr.mjcf.to_mjcf` chain without gravity each tendon chord spans one ball joint,
      so that Jacobian is block-diagonal and three coloured perturbations give it exactly
      (``jacobian="coloured"``: ~4 ``mj_forward`` per iteration); otherwise every column is
      perturbed (``"dense"``).
    * ``method="simulate"``: a damped simulation to rest, then Newton to polish. With
      ``tune_simulation`` (default) the solver picks its own timestep, armature and damping
      (which do not change the statics) and restores the model afterwards; else it steps the
      model as it is.
    * ``method="auto"``: Newton, then the simulation if Newton fails to converge.

    A result is ``converged`` only if ``‖f‖∞ ≤ atol + rtol·scale`` (scale: the largest
    actuator, passive or bias force), the equilibrium is stable (the symmetrised stiffness
    −∂f/∂q is positive definite) and MuJoCo raised no warning. MuJoCo silently resets mjData to
    ``qpos0`` with ``qvel = 0`` when a simulation becomes unstable; that state looks at rest and
    is detected and rejected (the solve clears the ``data.warning`` counters when it starts, so
    that every warning it reports is its own). Iteration, step and wall-time limits bound the
    solve; the wall time is checked before every finite-difference column and every batch of
    simulation steps, so it is exceeded by about one ``mj_forward`` and one step at most.

    Controls are checked first. A NaN, ±inf or |ctrl| > ``mujoco.mjMAXVAL`` in ``data.ctrl``,
    or a control outside the ``ctrlrange`` of a ``ctrllimited`` actuator (which MuJoCo would
    clamp silently, so the equilibrium would be that of another input; not checked when the
    model sets ``mjDSBL_CLAMPCTRL``) is not solved: the result is not converged, ``method`` is
    ``"none"`` and the reason names the control (``"ctrl[0] (actuator_1_1) = -inf …"``).

    Args:
        model, data: ``mujoco.MjModel`` and ``mujoco.MjData``; ``data.ctrl`` holds the input.
        qpos: initial guess (``model.nq``,); default: the current ``data.qpos``.
        method: ``"auto"``, ``"newton"`` or ``"simulate"``.
        rtol, atol: acceptance tolerance on ‖f‖∞ (relative, absolute in N·m), > 0.
        max_iter: Newton iterations per Newton phase, an int ≥ 1.
        max_step: largest change of one joint coordinate per Newton iteration (rad), > 0.
        time_limit: wall-time limit of the whole solve (s), > 0.
        max_steps: step limit of the simulation, an int ≥ 1.
        tune_simulation: let the simulation use its own stable, damped parameters (a bool).
        eps: finite-difference step (rad), > 0.
        jacobian: ``"auto"``, ``"coloured"`` or ``"dense"``.

    Returns:
        An :class:`EquilibriumResult`; ``data`` is left evaluated (``mj_forward``) at its
        ``qpos`` with ``qvel = 0``.
    """
    mj = import_mujoco()
    if method not in ("auto", "newton", "simulate"):
        raise ValueError(f"method: expected 'auto', 'newton' or 'simulate', got {method!r}")
    rtol = real_scalar("rtol", rtol, gt=0.0)
    atol = real_scalar("atol", atol, unit="N·m", gt=0.0)
    time_limit = real_scalar("time_limit", time_limit, unit="s", gt=0.0)
    eps = real_scalar("eps", eps, unit="rad", gt=0.0)
    max_step = real_scalar("max_step", max_step, unit="rad", gt=0.0)
    max_iter = integer("max_iter", max_iter, ge=1)
    max_steps = integer("max_steps", max_steps, ge=1)
    tune_simulation = boolean("tune_simulation", tune_simulation)
    if qpos is None:
        q0 = np.array(data.qpos, dtype=np.float64)
    else:
        q0 = real_array("qpos", qpos).reshape(-1)
        if q0.shape != (model.nq,):
            raise ValueError(f"qpos: expected shape ({model.nq},), got {np.shape(qpos)}")
        if not np.all(np.isfinite(q0)):
            raise ValueError("qpos: must be finite")
    s = _Solver(mj, model, data, rtol=rtol, atol=atol, eps=eps, time_limit=time_limit,
                jacobian=jacobian)

    def result(ok: bool, reason: str, meth: str, q: np.ndarray, kmin: float) -> EquilibriumResult:
        q = np.asarray(q, dtype=np.float64)
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mj.mj_forward(model, data)  # leave mjData fully evaluated at the result
        s.nforward += 1
        f = s.force()
        r = float(np.max(np.abs(f), initial=0.0)) if np.all(np.isfinite(f)) else math.inf
        tol = s.tolerance()
        warned = s.new_warnings()
        if ok and warned:
            ok, reason = False, f"MuJoCo raised {', '.join(warned)}: {reason}"
        elif warned and not all(w in reason for w in warned):
            reason = f"{reason} (MuJoCo raised {', '.join(w for w in warned if w not in reason)})"
        if ok and not r <= tol:
            ok, reason = False, f"residual ‖f‖∞ = {r:.3e} N·m above {tol:.3e}"
        return EquilibriumResult(
            converged=bool(ok), reason=reason, method=meth, residual=r, tolerance=tol,
            iterations=s.iterations, forward_calls=s.nforward, simulation_steps=s.nsteps,
            min_stiffness=float(kmin), warnings=warned,
            solve_time=time.perf_counter() - s.t0, qpos=_readonly(q),
        )

    # the input first: a control MuJoCo would reject or clamp is not the input asked for
    bad_ctrl = _control_problem(mj, model, data)
    if bad_ctrl is not None:
        data.qpos[:] = q0
        return result(False, f"{bad_ctrl}: no equilibrium solved", "none", q0, math.nan)
    # a chain without stiffness has no isolated static equilibrium: say so up front
    if model.njnt and np.any(np.asarray(model.jnt_stiffness) <= 0.0):
        data.qpos[:] = q0
        return result(False, "zero joint stiffness (bending_stiffness = 0): the chain has no "
                             "stable static equilibrium", "none", q0, math.nan)
    notes: List[str] = []
    try:
        if method in ("auto", "newton"):
            ok, q, why, kmin = s.solve_newton(q0, max_iter, max_step)
            if ok or method == "newton" or why.startswith("unstable"):
                return result(ok, why, "newton", q, kmin)
            notes.append(why)
        qs, note = s.simulate(q0, max_steps=max_steps, tune=tune_simulation)
        ok, q, why, kmin = s.solve_newton(qs, max_iter, max_step)
        prefix = "; ".join(notes + [f"damped simulation {note}"])
        return result(ok, f"{prefix}; then {why}", "simulation+newton", q, kmin)
    except _Fail as exc:
        reason = "; ".join(notes + [str(exc)])
        return result(False, reason, "simulation+newton" if method != "newton" else "newton",
                      np.array(data.qpos), math.nan)


# --------------------------------------------------------------------------------------------
# Geometry helpers
# --------------------------------------------------------------------------------------------


def _circle_residual(points: np.ndarray) -> float:
    """Largest distance (m) of the points from their best-fit circle (or line, if straight)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 3:
        return 0.0
    c0 = p.mean(axis=0)
    x = p - c0
    _, sv, vt = np.linalg.svd(x, full_matrices=False)
    scale = max(sv[0], 1e-300)
    if sv[1] <= 1e-12 * scale:  # collinear: a straight segment
        u = vt[0]
        return float(np.max(np.linalg.norm(x - np.outer(x @ u, u), axis=1)))
    e1, e2, nrm = vt[0], vt[1], vt[2]
    out = x @ nrm
    u, v = x @ e1, x @ e2
    # algebraic (Kåsa) fit u² + v² + D u + E v + F = 0, then geometric residual
    amat = np.stack([u, v, np.ones_like(u)], axis=1)
    rhs = -(u * u + v * v)
    sol, *_ = np.linalg.lstsq(amat, rhs, rcond=None)
    cu, cv = -0.5 * sol[0], -0.5 * sol[1]
    r2 = cu * cu + cv * cv - sol[2]
    if not r2 > 0:
        return math.inf
    rad = math.sqrt(r2)
    inplane = np.hypot(u - cu, v - cv) - rad
    return float(np.max(np.hypot(inplane, out)))


def _to_physical(q: np.ndarray, convention: str) -> np.ndarray:
    """q in the robot's convention → torsion-free (physical) [κ_i, ψ_i] (ERRATA E17)."""
    q = np.asarray(q, dtype=np.float64).copy()
    if convention == "paper":
        q[1::2] = np.cumsum(q[1::2])
    return q


def _from_physical(qp: np.ndarray, convention: str) -> np.ndarray:
    """Torsion-free [κ_i, ψ_i] → the robot's convention (paper: φ_i = ψ_i − ψ_{i−1})."""
    q = np.asarray(qp, dtype=np.float64).copy()
    if convention == "paper":
        psi = q[1::2].copy()
        q[1::2] = _wrap(np.diff(np.concatenate([[0.0], psi])))
    else:
        q[1::2] = _wrap(q[1::2])
    return q


# --------------------------------------------------------------------------------------------
# Comparison
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ComparisonReport:
    """One tdcr-vs-MuJoCo comparison (from :func:`compare` or :meth:`MujocoChain.compare`).

    All arrays are read-only copies; configurations use the robot's convention and the layout
    q = [κ1, φ1, κ2, φ2, …] (1/m, rad). Lengths in m, tensions in N, angles in rad.

    Attributes:
        mode: ``"tensions"``, ``"lengths"`` or ``"q"`` (MuJoCo joints driven from q, no solve).
        convention: the robot's frame convention.
        actuation: the MJCF actuation, ``"tension"`` or ``"length"``.
        disks_per_segment: disks per segment of the MuJoCo chain.
        inputs: the tensions (N), base-referenced target lengths (m) or q given.
        converged: the MuJoCo equilibrium was found and tdcr's own law (``model_law``)
            represents it (always True in mode ``"q"``).
        reason: why it converged or not, and any recovery that failed (see below).
        solve_time: wall time of the equilibrium solve (s), 0 in mode ``"q"``.
        equilibrium: the :class:`EquilibriumResult`, or None in mode ``"q"``.
        disk_frames: MuJoCo disk frames (1 + Σn, 4, 4): base disk, then each disk.
        tendon_lengths: MuJoCo tendon lengths (n_tendons,), base-referenced (``ten_length``).
        segment_tendon_lengths: each tendon's length inside its own segment (n_tendons,), from
            the MuJoCo hole sites.
        tensions: tendon pulls at the solution (n_tendons,), N; NaN in mode ``"q"``.
        q_predicted: the constant-curvature prediction the solver started from (tensions:
            κ = M/EI; lengths: tdcr's disk-law configuration of the targets; q: q).
        q_continuous: (κ, φ) recovered from the MuJoCo tendon lengths by the continuous law
            (26), (31): for disk chords it returns 2·tan(δ/2)/ds instead of κ (ERRATA E7).
        q_disk: (κ, φ) recovered by the chord-corrected (disk) law, δ = 2·atan(κ′ds/2): the
            exact configuration of an equilibrium without gravity.
        q_model: the q at which tdcr's FK is evaluated: q itself in mode ``"q"``, else tdcr's
            own length law for this robot per segment (``model_law``).
        model_law: ``"input"``, ``"disk"`` (every segment has ``disks``), ``"continuous"`` (no
            segment has) or ``"mixed"``.
        tip_position_error: ‖p_tip(tdcr forward(q_model)) − p(MuJoCo end disk)‖ (m).
        tip_rotation_error: angle between the two tip rotations (rad).
        max_disk_position_error: largest distance between a MuJoCo disk and the tdcr
            constant-curvature backbone point at the same arc length (m).
        chain_position_error, chain_rotation_error: largest position (m) and rotation (rad)
            error of tdcr's discrete-chain FK (``disk_frames`` of the torsion-free robot with
            these disks, at q_model) against the MuJoCo disks.
        circle_fit_residual: per segment, the largest distance of its MuJoCo disk centres
            (with its base disk) from their best-fit circle (m).
        tdcr_frames: tdcr ``forward(q_model)`` (m + 1, 4, 4).
        tdcr_backbone: tdcr ``backbone(q_model)`` points (K, 3).

    Recovery failures. The MuJoCo chain can curl beyond what a constant-curvature segment
    represents (κR ≥ 1 for a tendon, e.g. a very soft chain or an infeasible length target).
    The recovered configuration of such a law is then NaN and the reason says so; if it is
    the law of ``q_model`` (modes ``"tensions"`` and ``"lengths"``), ``q_model``,
    ``tdcr_frames``, ``tdcr_backbone`` and the five errors are NaN too and ``converged`` is
    False. The report is still returned: no exception is raised for a MuJoCo state.
    """

    mode: str
    convention: str
    actuation: str
    disks_per_segment: Tuple[int, ...]
    inputs: np.ndarray
    converged: bool
    reason: str
    solve_time: float
    equilibrium: Optional[EquilibriumResult]
    disk_frames: np.ndarray
    tendon_lengths: np.ndarray
    segment_tendon_lengths: np.ndarray
    tensions: np.ndarray
    q_predicted: np.ndarray
    q_continuous: np.ndarray
    q_disk: np.ndarray
    q_model: np.ndarray
    model_law: str
    tip_position_error: float
    tip_rotation_error: float
    max_disk_position_error: float
    chain_position_error: float
    chain_rotation_error: float
    circle_fit_residual: np.ndarray
    tdcr_frames: np.ndarray
    tdcr_backbone: np.ndarray


class MujocoChain:
    """A compiled MuJoCo disk-chain model of a robot, for repeated comparisons.

    Building it writes the MJCF (:func:`tdcr.mjcf.to_mjcf`) and compiles it once; each
    :meth:`compare` or :meth:`solve` then reuses the model and warm-starts from the last
    equilibrium when that is closer than the constant-curvature prediction.

    Args:
        robot: a :class:`tdcr.Robot` (either convention).
        disks_per_segment: int or one per segment; ``None``: each segment's ``disks`` or 10.
        bending_stiffness: EI per segment (N·m²).
        actuation: ``"tension"`` or ``"length"`` (see :func:`tdcr.mjcf.to_mjcf`).
        gravity: add gravity along −z.
        **mjcf_options: further keyword arguments of :func:`tdcr.mjcf.to_mjcf`.

    Attributes:
        robot, actuation, disks_per_segment, bending_stiffness, xml, model, data.
    """

    def __init__(self, robot: Any, disks_per_segment: Union[int, Sequence[int], None] = None,
                 bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
                 actuation: str = "tension", gravity: bool = False, **mjcf_options: Any) -> None:
        mj = import_mujoco()
        import tdcr  # noqa: PLC0415 (avoid an import cycle at module load)

        self._mj = mj
        self.robot = robot
        self.actuation = actuation
        self.gravity = bool(gravity)
        counts = disk_counts(robot, disks_per_segment)
        self.disks_per_segment: Tuple[int, ...] = tuple(counts)
        m = robot.n_segments
        self.bending_stiffness: Tuple[float, ...] = tuple(
            _per_segment("bending_stiffness", bending_stiffness, m, allow_zero=True))
        self.xml = to_mjcf(robot, disks_per_segment=list(counts),
                           bending_stiffness=list(self.bending_stiffness),
                           actuation=actuation, gravity=gravity, **mjcf_options)
        self.model = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(self.model)
        segs = list(robot.segments)
        self._phys = tdcr.Robot(
            [tdcr.Segment(s.length, s.tendon_radius, tendon_angles=list(s.tendon_angles),
                          disks=counts[i], radius=s.radius, max_curvature=s.max_curvature)
             for i, s in enumerate(segs)],
            convention="torsion_free",
        )
        self._segs = segs
        self._recovery: Dict[Tuple[Optional[int], ...], Any] = {}
        self._starts = np.concatenate([[0], np.cumsum([s.n_tendons for s in segs])]).astype(int)
        # site ids of every tendon's holes, per segment it traverses, with the base disk of
        # that segment first: holes[(i, j)][k] = [site ids from disk (k,0)…(k,n_k)]
        sid = lambda name: mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_SITE, name)  # noqa: E731
        from .mjcf import site_name  # noqa: PLC0415

        self._holes: Dict[Tuple[int, int], List[np.ndarray]] = {}
        for i in range(m):
            for j in range(segs[i].n_tendons):
                per = []
                prev = sid(site_name(i + 1, j + 1, 0, 0))
                for k in range(i + 1):
                    ids = [prev] + [sid(site_name(i + 1, j + 1, k + 1, x))
                                    for x in range(1, counts[k] + 1)]
                    per.append(np.asarray(ids, dtype=np.int64))
                    prev = ids[-1]
                self._holes[(i, j)] = per
        self._disk_bodies = np.arange(1, 1 + 1 + sum(counts))  # body 0 is the world
        self._last_qpos: Optional[np.ndarray] = None

    # -- configuration ↔ qpos -----------------------------------------------------------------
    def qpos_from_q(self, q: Sequence[float]) -> np.ndarray:
        """MuJoCo qpos (unit quaternions) of the chain bent as q (robot's convention)."""
        qp = _to_physical(np.asarray(q, dtype=np.float64), self.robot.convention)
        out = []
        for i, s in enumerate(self._segs):
            n = self.disks_per_segment[i]
            ds = s.length / n
            kappa, psi = qp[2 * i], qp[2 * i + 1]
            half = 0.5 * kappa * ds
            quat = [math.cos(half), -math.sin(half) * math.sin(psi),
                    math.sin(half) * math.cos(psi), 0.0]
            out.extend(quat * n)
        return np.asarray(out, dtype=np.float64)

    def _predict_tensions(self, tensions: np.ndarray) -> np.ndarray:
        """κ = M/EI per segment (physical): the moment of every tendon through the segment."""
        m = self.robot.n_segments
        qp = np.zeros(2 * m)
        for k in range(m):
            mx = my = 0.0
            for i in range(k, m):
                s = self._segs[i]
                for j, beta in enumerate(s.tendon_angles):
                    t = tensions[self._starts[i] + j]
                    mx += t * s.tendon_radius * math.cos(beta)
                    my += t * s.tendon_radius * math.sin(beta)
            ei = self.bending_stiffness[k]
            if ei > 0:
                qp[2 * k] = math.hypot(mx, my) / ei
                qp[2 * k + 1] = math.atan2(my, mx) if qp[2 * k] > 0 else 0.0
        return qp

    # -- measurement ----------------------------------------------------------------------------
    def _measure(self) -> Dict[str, Any]:
        d = self.data
        xpos = np.asarray(d.xpos)[self._disk_bodies]
        xmat = np.asarray(d.xmat)[self._disk_bodies].reshape(-1, 3, 3)
        frames = np.zeros((len(xpos), 4, 4))
        frames[:, :3, :3] = xmat
        frames[:, :3, 3] = xpos
        frames[:, 3, 3] = 1.0
        sites = np.asarray(d.site_xpos)
        seg_len = np.zeros(self.model.ntendon)
        for (i, j), per in self._holes.items():
            p = sites[per[i]]
            seg_len[self._starts[i] + j] = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
        return {"frames": frames, "ten_length": np.array(d.ten_length), "seg_len": seg_len}

    def _recover_all(self, seg_len: np.ndarray, law: Sequence[Optional[int]]) -> np.ndarray:
        """Torsion-free (κ, φ) from each tendon's length inside its own segment, by the core's
        inverse map with segment i's tendon law ``law[i]`` (None: continuous arcs, eq 26 with
        atan2 and 31, which returns κ′ = 2 tan(δ/2)/ds for disk chords; n: the disk chord
        law of ERRATA E7). The tolerance is loose on purpose: chords are shorter than arcs,
        and reporting that mismatch is the point of the comparison."""
        import tdcr  # noqa: PLC0415 (avoid an import cycle at module load)

        key = tuple(law)
        robot = self._recovery.get(key)
        if robot is None:
            robot = tdcr.Robot(
                [tdcr.Segment(s.length, s.tendon_radius, tendon_angles=list(s.tendon_angles),
                              disks=key[i]) for i, s in enumerate(self._segs)],
                convention="torsion_free",
            )
            self._recovery[key] = robot
        return robot.configuration(seg_len, "segment", tolerance=0.5)

    # -- public -------------------------------------------------------------------------------
    def solve(self, *, tensions: Optional[Sequence[float]] = None,
              lengths: Optional[Sequence[float]] = None, warm_start: bool = True,
              length_tolerance: float = 1e-4,
              **solver_options: Any) -> Tuple[EquilibriumResult, np.ndarray]:
        """Sets the controls and solves the static equilibrium.

        Give exactly one of ``tensions`` (N, pull ≥ 0, ``actuation="tension"``) or ``lengths``
        (m, base-referenced targets, ``actuation="length"``), each (n_tendons,) in
        ``robot.tendon_lengths`` order. Returns (result, q_predicted in the robot's convention).
        ``solver_options`` go to :func:`solve_equilibrium`. With ``lengths``, a result is
        converged only if every tendon ends within ``length_tolerance`` (m) of its target: a
        servo settles ``|force|/kp`` long, and an infeasible target leaves a tendon slack or
        overstretched.
        """
        mj, model, data = self._mj, self.model, self.data
        nt = model.ntendon
        if (tensions is None) == (lengths is None):
            raise ValueError("tensions, lengths: give exactly one of tensions= or lengths=")
        warm_start = boolean("warm_start", warm_start)
        length_tolerance = real_scalar("length_tolerance", length_tolerance, unit="m", gt=0.0)
        if tensions is not None:
            if self.actuation != "tension":
                raise ValueError("tensions= needs a chain built with actuation='tension'")
            u = real_array("tensions", tensions, "N").reshape(-1)
            if u.shape != (nt,):
                raise ValueError(f"tensions: expected shape ({nt},), got {np.shape(tensions)}")
            lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
            if not np.all(np.isfinite(u)) or np.any(u < 0.0) or np.any(u > hi):
                raise ValueError(
                    f"tensions: expected finite pulls in [0, {hi.max():g}] N (tendons only pull; "
                    f"raise max_tension to go higher), got {u.tolist()}")
            qp_pred = self._predict_tensions(u)
            note = ""
        else:
            if self.actuation != "length":
                raise ValueError("lengths= needs a chain built with actuation='length'")
            u = real_array("lengths", lengths, "m").reshape(-1)
            if u.shape != (nt,):
                raise ValueError(f"lengths: expected shape ({nt},), got {np.shape(lengths)}")
            if not np.all(np.isfinite(u)) or np.any(u <= 0.0):
                raise ValueError(f"lengths: expected finite positive lengths (m), got {u.tolist()}")
            note = ""
            try:
                qp_pred = np.asarray(self._phys.configuration(u, reference="base"), dtype=np.float64)
            except (ValueError, RuntimeError) as exc:  # tdcr: infeasible target
                qp_pred = np.zeros(2 * self.robot.n_segments)
                note = f"tdcr found the length target infeasible ({exc}); started straight"
        data.ctrl[:] = u
        q_start = self.qpos_from_q(_from_physical(qp_pred, self.robot.convention))
        t0 = time.perf_counter()
        if warm_start and self._last_qpos is not None:
            # start from whichever of the prediction and the last equilibrium is closer
            if _static_residual(mj, model, data, self._last_qpos) < _static_residual(
                    mj, model, data, q_start):
                q_start = self._last_qpos
        t_pick = time.perf_counter() - t0
        result = solve_equilibrium(model, data, q_start, **solver_options)
        result = _replace(result, solve_time=result.solve_time + t_pick)
        if lengths is not None and result.converged:
            err = np.abs(np.asarray(data.ten_length) - u)
            tol = length_tolerance
            if float(err.max()) > tol:
                worst = int(np.argmax(err))
                slack = float(data.actuator_force[worst]) >= 0.0
                why = ("slack (pull-only servo at zero force)" if slack
                       else f"pulled with {-float(data.actuator_force[worst]):.3g} N")
                extra = f"; {note}" if note else ""
                result = _replace(result, converged=False, reason=(
                    f"length target not reached: tendon {worst} is {err[worst]:.3e} m off its "
                    f"target (> {tol:g} m), {why}: infeasible length target{extra}"))
            elif note:
                result = _replace(result, reason=f"{result.reason}; {note}")
        elif note:
            result = _replace(result, reason=f"{result.reason}; {note}")
        if result.converged:
            self._last_qpos = np.array(result.qpos)
        return result, _from_physical(qp_pred, self.robot.convention)

    def compare(self, *, tensions: Optional[Sequence[float]] = None,
                lengths: Optional[Sequence[float]] = None, q: Optional[Sequence[float]] = None,
                warm_start: bool = True, points_per_segment: int = 40,
                **solver_options: Any) -> ComparisonReport:
        """Runs MuJoCo for one input and compares it with tdcr. Give exactly one of
        ``tensions``, ``lengths`` (see :meth:`solve`) or ``q`` (robot's convention; the MuJoCo
        joints are set from it, no equilibrium is solved). Returns a :class:`ComparisonReport`.
        """
        given = [x is not None for x in (tensions, lengths, q)]
        if sum(given) != 1:
            raise ValueError("tensions, lengths, q: give exactly one of tensions=, lengths= or q=")
        points_per_segment = integer("points_per_segment", points_per_segment, ge=1)
        mj, model, data = self._mj, self.model, self.data
        robot = self.robot
        conv = robot.convention
        m = robot.n_segments
        nt = model.ntendon
        eq: Optional[EquilibriumResult] = None
        if q is not None:
            qin = real_array("q", q).reshape(-1)
            if qin.shape != (2 * m,):
                raise ValueError(f"q: expected shape ({2 * m},), got {np.shape(q)}")
            if not np.all(np.isfinite(qin)):
                raise ValueError("q: must be finite")
            data.qpos[:] = self.qpos_from_q(qin)
            data.qvel[:] = 0.0
            data.ctrl[:] = 0.0
            mj.mj_forward(model, data)
            mode, inputs, converged = "q", qin, True
            reason = "MuJoCo joints set from q (kinematic comparison, no equilibrium solved)"
            solve_time = 0.0
            q_pred = qin
            tens = np.full(nt, np.nan)
        else:
            eq, q_pred = self.solve(tensions=tensions, lengths=lengths, warm_start=warm_start,
                                    **solver_options)
            mode = "tensions" if tensions is not None else "lengths"
            inputs = np.asarray(tensions if tensions is not None else lengths, dtype=np.float64)
            converged, reason, solve_time = eq.converged, eq.reason, eq.solve_time
            data.qpos[:] = eq.qpos
            data.qvel[:] = 0.0
            mj.mj_forward(model, data)
            tens = np.zeros(nt)
            f = np.asarray(data.actuator_force)
            for a in range(model.nu):
                t = int(model.actuator_trnid[a, 0])
                tens[t] += -float(model.actuator_gear[a, 0]) * f[a]
        meas = self._measure()
        counts = self.disks_per_segment
        notes: List[str] = []

        def recover(law: Sequence[Optional[int]], field: str, law_name: str) -> np.ndarray:
            # the MuJoCo chain can curl past what a constant-curvature segment can represent
            # (κR ≥ 1, e.g. a very soft chain or an infeasible length target): that is a
            # finding of the comparison, reported in the reason, never an exception (and the
            # core's message names its own argument, "lengths", which the user did not give)
            try:
                return _from_physical(self._recover_all(meas["seg_len"], law), conv)
            except ValueError as exc:
                msg = str(exc)
                msg = msg[len("lengths: "):] if msg.startswith("lengths: ") else msg
                notes.append(f"{field} is NaN: the MuJoCo chain's tendon lengths map to no "
                             f"configuration under the {law_name} law ({msg})")
                return np.full(2 * m, np.nan)

        q_cont = recover([None] * m, "q_continuous", "continuous")
        q_disk = recover(list(counts), "q_disk", "disk")
        if mode == "q":
            q_model, law = np.asarray(inputs), "input"
        else:
            own = [s.disks for s in self._segs]
            law = ("disk" if all(x is not None for x in own)
                   else "continuous" if all(x is None for x in own) else "mixed")
            if own == [None] * m:
                q_model = q_cont
            elif own == list(counts):
                q_model = q_disk
            else:
                q_model = recover(own, "q_model", law)
            if not np.all(np.isfinite(q_model)):
                converged = False  # tdcr cannot represent this MuJoCo state: no comparison
                notes.append(f"not compared (not converged): the robot's own {law} law cannot "
                             f"represent the MuJoCo chain, so q_model, the tdcr frames and "
                             f"every error are NaN")
        if notes:
            reason = "; ".join([reason] + notes)
        frames = meas["frames"]
        compared = bool(np.all(np.isfinite(q_model)))
        q_eval = q_model if compared else np.zeros(2 * m)
        tdcr_frames = np.asarray(robot.forward(q_eval), dtype=np.float64)
        tip_pos = float(np.linalg.norm(tdcr_frames[-1, :3, 3] - frames[-1, :3, 3]))
        tip_rot = _rotation_angle(tdcr_frames[-1, :3, :3], frames[-1, :3, :3])
        # disks against the continuous arc at the same arc length
        s_all = [0.0]
        acc = 0.0
        for i, s in enumerate(self._segs):
            ds = s.length / counts[i]
            s_all.extend(acc + ds * np.arange(1, counts[i] + 1))
            acc += s.length
        total = robot.total_length
        arc_pts = np.array([np.asarray(robot.frame_at(q_eval, min(float(x), total)))[:3, 3]
                            for x in s_all])
        max_disk = float(np.max(np.linalg.norm(arc_pts - frames[:, :3, 3], axis=1)))
        chain = np.asarray(self._phys.disk_frames(_to_physical(q_eval, conv)), dtype=np.float64)
        chain_pos = float(np.max(np.linalg.norm(chain[:, :3, 3] - frames[:, :3, 3], axis=1)))
        chain_rot = max(_rotation_angle(a[:3, :3], b[:3, :3]) for a, b in zip(chain, frames))
        backbone = np.asarray(robot.backbone(q_eval, points_per_segment), dtype=np.float64)
        if not compared:
            tdcr_frames = np.full_like(tdcr_frames, np.nan)
            backbone = np.full_like(backbone, np.nan)
            tip_pos = tip_rot = max_disk = chain_pos = chain_rot = math.nan
        circ = []
        start = 0
        for i in range(m):
            pts = frames[start:start + counts[i] + 1, :3, 3]
            circ.append(_circle_residual(pts))
            start += counts[i]
        return ComparisonReport(
            mode=mode, convention=conv, actuation=self.actuation,
            disks_per_segment=tuple(counts), inputs=_readonly(inputs),
            converged=bool(converged), reason=reason, solve_time=float(solve_time),
            equilibrium=eq, disk_frames=_readonly(frames),
            tendon_lengths=_readonly(meas["ten_length"]),
            segment_tendon_lengths=_readonly(meas["seg_len"]), tensions=_readonly(tens),
            q_predicted=_readonly(q_pred), q_continuous=_readonly(q_cont),
            q_disk=_readonly(q_disk), q_model=_readonly(q_model), model_law=law,
            tip_position_error=tip_pos, tip_rotation_error=tip_rot,
            max_disk_position_error=max_disk, chain_position_error=chain_pos,
            chain_rotation_error=float(chain_rot), circle_fit_residual=_readonly(circ),
            tdcr_frames=_readonly(tdcr_frames), tdcr_backbone=_readonly(backbone),
        )


def _static_residual(mj: Any, model: Any, data: Any, qpos: np.ndarray) -> float:
    """‖qfrc_actuator + qfrc_passive − qfrc_bias‖∞ at qpos, qvel = 0 (statics stages only)."""
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    for stage in (mj.mj_kinematics, mj.mj_comPos, mj.mj_tendon, mj.mj_transmission,
                  mj.mj_fwdVelocity, mj.mj_fwdActuation):
        stage(model, data)
    f = np.asarray(data.qfrc_actuator) + np.asarray(data.qfrc_passive) - np.asarray(data.qfrc_bias)
    r = float(np.max(np.abs(f), initial=0.0))
    return r if math.isfinite(r) else math.inf


def _replace(res: EquilibriumResult, **changes: Any) -> EquilibriumResult:
    import dataclasses  # noqa: PLC0415

    return dataclasses.replace(res, **changes)


def compare(
    robot: Any,
    *,
    tensions: Optional[Sequence[float]] = None,
    lengths: Optional[Sequence[float]] = None,
    q: Optional[Sequence[float]] = None,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
    gravity: bool = False,
    mjcf_options: Optional[Dict[str, Any]] = None,
    **solver_options: Any,
) -> ComparisonReport:
    """Compares tdcr with a MuJoCo disk chain of ``robot`` for one input.

    Give exactly one of:

    * ``tensions`` (n_tendons,) N: tendon pulls; MuJoCo (motor actuators) is solved for its
      static equilibrium, started from the constant-curvature prediction κ = M/EI.
    * ``lengths`` (n_tendons,) m: base-referenced target lengths of pull-only position servos
      (see :func:`tdcr.mjcf.to_mjcf`); started from tdcr's disk-law configuration of them. A
      target the chain cannot reach within 1e-4 m is reported as not converged.
    * ``q`` (2m,) in the robot's convention: the MuJoCo joints are set from q (no solve).

    Builds and compiles the model on every call; use :class:`MujocoChain` to reuse it.
    ``mjcf_options`` go to :func:`tdcr.mjcf.to_mjcf`, ``solver_options`` to
    :func:`solve_equilibrium`. Returns a frozen :class:`ComparisonReport`.
    """
    actuation = "length" if lengths is not None else "tension"
    chain = MujocoChain(robot, disks_per_segment, bending_stiffness, actuation, gravity,
                        **(mjcf_options or {}))
    return chain.compare(tensions=tensions, lengths=lengths, q=q, **solver_options)


def plot_comparison(report: ComparisonReport, ax: Any = None, *, show_disks: bool = True) -> Dict[str, Any]:
    """Overlays tdcr's constant-curvature backbone and the MuJoCo disk chain of ``report``.

    Draws on ``ax`` (a 3-D axes; a 2-D axes gets the x–z projection), or on a new
    ``matplotlib.figure.Figure`` (no pyplot, so it is safe headless) when ``ax`` is None. Never
    calls ``plt.show()``.

    Returns:
        A dict of the artists: ``"tdcr"`` (backbone line), ``"mujoco"`` (disk-centre polyline),
        ``"disks"`` (disk-centre markers, if ``show_disks``), ``"tip"`` (the two tips), and
        ``"ax"``.
    """
    if ax is None:
        from matplotlib.figure import Figure  # noqa: PLC0415

        fig = Figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d")
    three_d = hasattr(ax, "zaxis")
    bb = np.asarray(report.tdcr_backbone)
    pts = np.asarray(report.disk_frames)[:, :3, 3]
    tip = np.asarray(report.tdcr_frames)[-1, :3, 3]
    artists: Dict[str, Any] = {}
    status = "" if report.converged else " (not converged)"
    if three_d:
        (artists["tdcr"],) = ax.plot(bb[:, 0], bb[:, 1], bb[:, 2], "-", lw=2, color="C0",
                                     label="tdcr (constant curvature)")
        (artists["mujoco"],) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "--", lw=1, color="C3",
                                       label=f"MuJoCo disk chain{status}")
        if show_disks:
            (artists["disks"],) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "o", ms=3, color="C3")
        (artists["tip"],) = ax.plot([tip[0], pts[-1, 0]], [tip[1], pts[-1, 1]],
                                    [tip[2], pts[-1, 2]], "k*", ms=8)
        allp = np.vstack([bb, pts])
        allp = allp[np.all(np.isfinite(allp), axis=1)]  # (NaN tdcr side: not compared)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        c, r = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-6)
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[1] - r, c[1] + r)
        ax.set_zlim(c[2] - r, c[2] + r)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    else:
        (artists["tdcr"],) = ax.plot(bb[:, 0], bb[:, 2], "-", lw=2, color="C0",
                                     label="tdcr (constant curvature)")
        (artists["mujoco"],) = ax.plot(pts[:, 0], pts[:, 2], "--", lw=1, color="C3",
                                       label=f"MuJoCo disk chain{status}")
        if show_disks:
            (artists["disks"],) = ax.plot(pts[:, 0], pts[:, 2], "o", ms=3, color="C3")
        (artists["tip"],) = ax.plot([tip[0], pts[-1, 0]], [tip[2], pts[-1, 2]], "k*", ms=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
    ax.set_title(f"tip error {1e3 * report.tip_position_error:.3g} mm, "
                 f"{math.degrees(report.tip_rotation_error):.3g}°")
    ax.legend(loc="best", fontsize="small")
    artists["ax"] = ax
    return artists
