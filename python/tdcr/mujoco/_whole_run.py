"""The checks of an execution at every MuJoCo step, not only at the plan's samples: the tip
against the plan's tip at that time, slack and saturation of the pulls, and the clearance.

Step i is the state at ``i·timestep`` (:class:`~tdcr.mujoco._simulate.Steps`). The planned tip
there is the forward kinematics of the plan's q interpolated linearly between the two samples
around it (a plan is piecewise linear in its own coordinates ``plan.q`` between samples), by
batched ``robot.forward`` calls of at most ``FK_CHUNK`` steps each. Tracking is checked over
the plan's duration (steps 0 … ``sample_steps[-1]``), slack, saturation and clearance over the
whole run including the settle phase. A tendon's pull is needed at a step between two samples
where it is needed at both (at the settle phase: at the last sample). Units SI (m, N, s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np

from ._simulate import Run, frames_of
from ._tensions import pulls

__all__ = ["WholeRun", "whole_run"]

#: Most steps per batched forward-kinematics call.
FK_CHUNK = 8192


@dataclass(frozen=True)
class WholeRun:
    """The worst values over every MuJoCo step of a run and the first step of each failure.

    worst_tip_deviation, worst_tip_deviation_time: the largest distance of the simulated tip
        from the plan's tip at the same time over the plan's duration (m), and when (s; NaN
        without any finite step).
    min_clearance, min_clearance_time, min_clearance_obstacle: the smallest clearance of the
        simulated backbone over the run (m; +inf without obstacles), when (s; NaN without)
        and to which obstacle (−1 without).
    first_deviation, first_slack, first_saturation, first_penetration: (step, detail) of the
        first step where the tip was beyond ``tolerance`` (detail: the deviation, m), a needed
        pull was 0 or one reached ``max_tension`` (detail: the tendon), or the clearance was
        below 0 (detail: the obstacle); None where none.
    steps: steps checked (finite states); steps_tracked: those of the plan's duration.
    """

    worst_tip_deviation: float
    worst_tip_deviation_time: float
    min_clearance: float
    min_clearance_time: float
    min_clearance_obstacle: int
    first_deviation: Optional[Tuple[int, float]]
    first_slack: Optional[Tuple[int, int]]
    first_saturation: Optional[Tuple[int, int]]
    first_penetration: Optional[Tuple[int, int]]
    steps: int
    steps_tracked: int


def _planned_tips(plan: Any, sample_steps: np.ndarray, n: int) -> np.ndarray:
    """(n, 3) the plan's tip at steps 0 … n − 1 (q interpolated in the plan's coordinates)."""
    from .. import _core

    q = np.asarray(plan.q, dtype=np.float64)
    at = np.arange(n, dtype=np.float64)
    out = np.empty((n, 3))
    for a in range(0, n, FK_CHUNK):
        x = at[a : a + FK_CHUNK]
        qi = np.stack([np.interp(x, sample_steps, q[:, c]) for c in range(q.shape[1])], axis=1)
        if plan.coordinates != "kappa_phi":
            qi = np.asarray(_core.to_kappa_phi(qi), dtype=np.float64)
        out[a : a + len(x)] = np.asarray(plan.robot.forward(qi))[:, -1, :3, 3]
    return out


def _needed(needed: np.ndarray, sample_steps: np.ndarray, n: int) -> np.ndarray:
    """(n, n_tendons) where each step needs each pull: at a sample its own, between two
    samples where both need it, after the last sample the last's."""
    i = np.arange(n)
    k = np.clip(np.searchsorted(sample_steps, i, side="right") - 1, 0, len(sample_steps) - 1)
    k1 = np.minimum(k + 1, len(sample_steps) - 1)
    at_sample = sample_steps[k] == i
    return np.where(at_sample[:, None], needed[k], needed[k] & needed[k1])


def _first(mask: np.ndarray) -> Optional[Tuple[int, int]]:
    """(step, column) of the first True of a (n, c) mask, or None."""
    hit = np.argwhere(mask)
    return (int(hit[0, 0]), int(hit[0, 1])) if len(hit) else None


def whole_run(setup: Any, run: Run) -> WholeRun:
    """The checks of ``run`` at every step (see the module docs)."""
    st = run.steps
    dt = setup.timestep
    steps = np.asarray(setup.sample_steps, dtype=np.int64)
    n = len(st.tip_xpos)
    ok = np.all(np.isfinite(st.tip_xpos), axis=1)
    # tracking over the plan's duration
    n_track = min(n, int(steps[-1]) + 1)
    tip = frames_of(setup.probe, st.tip_xpos[:n_track, None, :], st.tip_xmat[:n_track, None, :], [-1])[:, 0, :3, 3]
    dev = np.full(n_track, np.nan)
    good = ok[:n_track]
    if np.any(good):
        planned = _planned_tips(setup.plan, steps, n_track)
        dev[good] = np.linalg.norm(tip[good] - planned[good], axis=1)
    if np.any(good):
        kd = int(np.nanargmax(dev))
        worst, worst_t = float(dev[kd]), kd * dt
    else:
        worst, worst_t = math.nan, math.nan
    over = np.nonzero(np.nan_to_num(dev, nan=-np.inf) > setup.opts.tracking_tolerance)[0]
    first_dev = (int(over[0]), float(dev[over[0]])) if len(over) else None
    # pulls
    tens = pulls(setup.probe.gears, st.actuator_force[:, np.asarray(setup.probe.actuator_ids)])
    fin = np.all(np.isfinite(tens), axis=1)[:, None]
    needed = _needed(np.asarray(setup.needed, dtype=bool), steps, n)
    first_slack = _first(fin & (tens <= 0.0) & needed)
    first_sat = _first(fin & (tens >= setup.opts.max_tension * (1.0 - 1e-12)))
    # clearance
    cl = st.clearance
    if np.any(np.isfinite(cl)):
        kc = int(np.nanargmin(cl))
        min_cl, min_cl_t, min_ob = float(cl[kc]), kc * dt, int(st.obstacle[kc])
    else:
        min_cl, min_cl_t, min_ob = math.inf, math.nan, -1
    inside = np.nonzero(np.nan_to_num(cl, nan=np.inf) < 0.0)[0]
    first_pen = (int(inside[0]), int(st.obstacle[inside[0]])) if len(inside) else None
    return WholeRun(
        worst_tip_deviation=worst,
        worst_tip_deviation_time=worst_t,
        min_clearance=min_cl,
        min_clearance_time=min_cl_t,
        min_clearance_obstacle=min_ob,
        first_deviation=first_dev,
        first_slack=first_slack,
        first_saturation=first_sat,
        first_penetration=first_pen,
        steps=int(np.count_nonzero(ok)),
        steps_tracked=int(np.count_nonzero(good)),
    )
