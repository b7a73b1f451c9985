"""The one sign convention between MuJoCo actuators and tendon pulls.

MuJoCo's force on a tendon is ``gear·actuator_force`` and is negative when it shortens the
tendon, i.e. when the tendon pulls. So the pull (tension, N, positive when pulling) of an
actuator on a tendon is ``−gear·actuator_force``; for a motor (fixed gain, no bias),
``actuator_force = gain·ctrl`` and the pull is ``sign·ctrl`` with ``sign = −gear·gain``
(+1 for tdcr's own motors, ``gear = −1``; −1 for models with ``ctrl = −tension``).

Units are SI: N.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

__all__ = ["TRN_TENDON", "actuator_pull", "motor_sign", "pulls", "tendon_pulls"]

TRN_TENDON = 3  # mjtTrn.mjTRN_TENDON, checked against mujoco in from_model


def motor_sign(model: Any, a: int) -> float:
    """``sign`` of motor ``a`` in ``tension = sign·ctrl``: −gear·gain."""
    return -float(model.actuator_gear[a, 0]) * float(model.actuator_gainprm[a, 0])


def actuator_pull(model: Any, data: Any, a: int) -> float:
    """The pull (N) actuator ``a`` exerts on its tendon in ``data``: −gear·actuator_force."""
    return -float(model.actuator_gear[a, 0]) * float(data.actuator_force[a])


def pulls(gears: np.ndarray, actuator_force: np.ndarray) -> np.ndarray:
    """Pulls (N) of actuators with ``gears`` (k,) from their forces (..., k): −gear·actuator_force,
    batched (:func:`actuator_pull` of one actuator)."""
    return -np.asarray(gears, dtype=np.float64) * np.asarray(actuator_force, dtype=np.float64)


def tendon_pulls(model: Any, data: Any, index: Mapping[int, int], n: int) -> np.ndarray:
    """Pull (N) on each of ``n`` tendons: the sum over the actuators on MuJoCo tendon ``t`` of
    their :func:`actuator_pull`, stored at ``index[t]`` (tendons not in ``index`` are skipped)."""
    out = np.zeros(n)
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != TRN_TENDON:
            continue
        t = index.get(int(model.actuator_trnid[a, 0]))
        if t is not None:
            out[t] += actuator_pull(model, data, a)
    return out
