"""Position-servo models settled to tendon length targets: :meth:`MujocoModelMap.solve`
with ``lengths=`` (:func:`solve_lengths`).

A MuJoCo ``<position>`` servo on a tendon pulls with ``kp·(ctrl − gear·length)`` (pull-only
when its ``forcerange`` is ``[−F, 0]``). It settles ``|force|/kp`` longer than its target, so a
result counts as converged only when every tendon ends within a tolerance of its target; an
infeasible target (a tendon slack, or pulled past what the chain can follow) is reported; the
pull is ``−gear·actuator_force`` (:mod:`~tdcr.mujoco._tensions`), whatever the gear's sign.

Units are SI: m, N.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Optional, Tuple

import numpy as np

from .._validate import real_array, real_scalar
from ._tensions import actuator_pull
from ._util import _to_physical
from .equilibrium import EquilibriumResult, _replace, solve_equilibrium

__all__ = ["solve_lengths"]


def solve_lengths(
    mp: Any,
    lengths: Any,
    data: Any,
    qpos: Any,
    tol: float,
    solver_options: Mapping[str, Any],
    pick: Optional[Callable[[np.ndarray], np.ndarray]] = None,
) -> Tuple[EquilibriumResult, Optional[np.ndarray]]:
    """The equilibrium of ``mp``'s model (a :class:`~tdcr.mujoco.model_map.MujocoModelMap`)
    with every mapped tendon's position servo driven to ``lengths`` (m, MuJoCo ``ten_length``,
    tdcr order): ``ctrl = gear × target``, started from ``qpos`` or from tdcr's disk-law
    configuration of the targets (passed through ``pick``, e.g. a warm start, if given); not
    converged unless every tendon ends within ``tol`` (m). ``data`` is left at the result.
    Returns the result and the torsion-free start configuration (None when ``qpos`` is given)."""
    tol = real_scalar("length_tolerance", tol, unit="m", gt=0.0)
    u = _set_targets(mp, lengths, data)
    note, q0 = "", None
    if qpos is None:
        q0, note = _start(mp, u)
        qpos = mp.qpos_from_q(q0)
        if pick is not None:
            qpos = pick(qpos)
    result = solve_equilibrium(mp.model, data, qpos, **solver_options)
    if result.converged:
        err = np.abs(np.asarray(data.ten_length)[list(mp.tendon_ids)] - u)
        if float(err.max()) > tol:
            k = int(np.argmax(err))
            pull = actuator_pull(mp.model, data, mp.actuator_ids[k])
            why = "slack (pull-only servo at zero force)" if pull <= 0.0 else f"pulled with {pull:.3g} N"
            reason = (
                f"length target not reached: tdcr tendon {k} is {err[k]:.3e} m off its target "
                f"(> {tol:g} m), {why}: infeasible length target" + (f"; {note}" if note else "")
            )
            return _replace(result, converged=False, reason=reason), q0
    return (_replace(result, reason=f"{result.reason}; {note}") if note else result), q0


def _set_targets(mp: Any, lengths: Any, data: Any) -> np.ndarray:
    """``lengths`` checked (one finite positive length per tendon, each on a position servo)
    and set as the servos' ``ctrl = gear × target``."""
    model = mp.model
    n = len(mp.tendon_ids)
    u = real_array("lengths", lengths, "m").reshape(-1)
    if u.shape != (n,):
        raise ValueError(f"lengths: expected shape ({n},) (one per tendon, tdcr order), got {np.shape(lengths)}")
    if not np.all(np.isfinite(u)) or np.any(u <= 0.0):
        raise ValueError(f"lengths: expected finite positive lengths (m), got {u.tolist()}")
    for k, kind in enumerate(mp.actuator_kinds):
        a = mp.actuator_ids[k]
        servo = kind == "position" and float(model.actuator_biasprm[a, 1]) == -float(model.actuator_gainprm[a, 0])
        if not servo:
            raise ValueError(
                f"lengths: tdcr tendon {k} (MuJoCo tendon {mp.tendon_ids[k]}) has no position "
                f"servo ({kind}), so no length can be set"
            )
        data.ctrl[a] = float(model.actuator_gear[a, 0]) * u[k]
    return u


def _start(mp: Any, u: np.ndarray) -> Tuple[np.ndarray, str]:
    """tdcr's torsion-free disk-law configuration of the targets (without the termination
    chords), or the straight one and why."""
    base = u - np.asarray(mp.termination_lengths)
    try:
        q0 = np.asarray(mp.robot.configuration(base, reference="base"), dtype=np.float64)
    except (ValueError, RuntimeError) as exc:  # tdcr: infeasible target
        return np.zeros(2 * mp.robot.n_segments), f"tdcr found the length target infeasible ({exc}); started straight"
    return _to_physical(q0, mp.robot.convention), ""
