"""Shared pieces of :func:`tdcr.mujoco.execute` and :meth:`MujocoModelMap.execute`: argument
checks, the sample steps, the clearance of the simulated backbone and the verdict."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, List, Optional, Sequence, Tuple

import numpy as np

from .._validate import real_scalar
from ._execution_report import ExecutionReport
from ._simulate import Run
from ._whole_run import WholeRun, whole_run

__all__ = ["Options", "Setup", "check_plan", "finish", "sample_steps_of", "validate_common"]

_ACTUATIONS = ("length", "tension")


@dataclass(frozen=True)
class Options:
    """The validated common options of an execution."""

    actuation: str
    gravity: Tuple[float, float, float]
    settle: float
    timestep: Optional[float]
    tracking_tolerance: float
    pretension: Optional[float]
    max_tension: float


def check_plan(plan: Any) -> None:
    """TypeError unless ``plan`` is a :class:`tdcr.Plan` with at least two samples."""
    from ..planning import Plan

    if not isinstance(plan, Plan):
        raise TypeError(f"plan: expected a tdcr.Plan (from tdcr.plan_dcm), got {type(plan).__name__}")
    t = np.asarray(plan.t, dtype=np.float64)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ValueError("plan: its t must hold at least two finite, increasing sample times (s)")


def same_robot(a: Any, b: Any) -> Optional[str]:
    """Why robots ``a`` and ``b`` differ (segments, lengths, tendons), or None."""
    if a.n_segments != b.n_segments:
        return f"{a.n_segments} segments against {b.n_segments}"
    for i, (x, y) in enumerate(zip(a.segments, b.segments)):
        if x.n_tendons != y.n_tendons:
            return f"segment {i + 1} has {x.n_tendons} tendons against {y.n_tendons}"
        pairs = [("length", x.length, y.length), ("tendon radius", x.tendon_radius, y.tendon_radius)]
        pairs += [(f"tendon angle {j}", u, v) for j, (u, v) in enumerate(zip(x.tendon_angles, y.tendon_angles))]
        for what, u, v in pairs:
            if abs(u - v) > 1e-9 * max(1.0, abs(u)):
                return f"segment {i + 1}: {what} {u:.9g} against {v:.9g}"
    return None


def validate_common(
    actuation: Any,
    gravity: Any,
    settle: Any,
    timestep: Any,
    tracking_tolerance: Any,
    pretension: Any,
    max_tension: Any,
    plan: Any,
) -> Options:
    """The common options, checked and named (ValueError/TypeError naming the argument)."""
    from .mjcf import _gravity

    if actuation not in _ACTUATIONS:
        raise ValueError(f"actuation: expected one of {_ACTUATIONS}, got {actuation!r}")
    if gravity is None:
        g = (0.0, 0.0, 0.0)
    elif isinstance(gravity, (bool, np.bool_)):
        raise TypeError("gravity: expected None or a 3-vector (m/s², base frame), got a bool")
    else:
        gx, gy, gz = _gravity(gravity)
        g = (gx, gy, gz)
    settle = real_scalar("settle", settle, unit="s", ge=0.0)
    if timestep is not None:
        timestep = real_scalar("timestep", timestep, unit="s", gt=0.0)
    tol = (
        float(plan.tracking_tolerance)
        if tracking_tolerance is None
        else real_scalar("tracking_tolerance", tracking_tolerance, unit="m", gt=0.0)
    )
    return Options(
        actuation=actuation,
        gravity=g,
        settle=settle,
        timestep=timestep,
        tracking_tolerance=tol,
        pretension=None if pretension is None else real_scalar("pretension", pretension, unit="N", ge=0.0),
        max_tension=real_scalar("max_tension", max_tension, unit="N", gt=0.0),
    )


def sample_steps_of(t: np.ndarray, dt: float) -> np.ndarray:
    """The MuJoCo step after which each sample is taken: round((t − t0)/dt); ValueError when two
    samples fall on the same step (a timestep longer than the sample spacing)."""
    rel = np.asarray(t, dtype=np.float64) - float(t[0])
    steps = np.rint(rel / dt).astype(np.int64)
    if np.any(np.diff(steps) <= 0):
        raise ValueError(f"timestep: {dt:g} s is not shorter than the plan's sample spacing {np.diff(rel).min():g} s")
    return steps


def start_at_rest(mj: Any, model: Any, data: Any, ctrl0: np.ndarray, qpos0: np.ndarray) -> Tuple[Any, Any, Any]:
    """Sets ``data`` at rest in MuJoCo's static equilibrium under ``ctrl0`` (from ``qpos0``),
    at time 0 with the warning counters cleared; returns (EquilibriumResult, qpos, qvel)."""
    from .equilibrium import solve_equilibrium

    data.ctrl[:] = ctrl0
    eq = solve_equilibrium(model, data, qpos0)
    data.qpos[:] = eq.qpos
    data.qvel[:] = 0.0
    data.time = 0.0
    data.warning.number[:] = 0
    return eq, np.array(data.qpos), np.array(data.qvel)


@dataclass(frozen=True)
class Setup:
    """Everything of an execution besides the raw :class:`~tdcr.mujoco._simulate.Run`."""

    plan: Any
    actuation: str
    opts: Options
    xml: str
    omega: float
    initial_qpos: np.ndarray
    initial_qvel: np.ndarray
    ctrl: np.ndarray
    sample_steps: np.ndarray
    timestep: float
    planned_tips: np.ndarray
    target_lengths: np.ndarray
    feedforward: np.ndarray
    needed: np.ndarray
    kp: np.ndarray
    kv: np.ndarray
    equilibrium: Any
    polyline: Callable[[np.ndarray], np.ndarray]
    piece_radii: np.ndarray
    tendon_label: Callable[[int], str]
    wall0: float
    probe: Any


def clearance(polylines: np.ndarray, radii: np.ndarray, obstacles: Sequence[Any]) -> np.ndarray:
    """(T, n_obstacles) clearance (m) of polylines (T, P, 3) with tdcr's distance code (each
    straight piece a κ = 0 arc); rows that are not finite give NaN."""
    from .. import _core
    from ..planning import _obstacle_tuple

    out = np.full((len(polylines), len(obstacles)), np.nan)
    ok = np.all(np.isfinite(polylines.reshape(len(polylines), -1)), axis=1)
    if obstacles and np.any(ok):
        tuples = [_obstacle_tuple(i, o) for i, o in enumerate(obstacles)]
        res = _core._polyline_clearance(np.ascontiguousarray(polylines[ok]), radii, tuples)
        out[ok] = res["clearance"]
    return out


def _earliest(*hits: Optional[Tuple[float, Any]]) -> Optional[Tuple[float, Any]]:
    """The earliest of (time, detail) pairs that are not None."""
    found = [h for h in hits if h is not None]
    return min(found, key=lambda h: h[0]) if found else None


def _sample_hit(t: np.ndarray, mask: np.ndarray) -> Optional[Tuple[float, int]]:
    """(time, column) of the first True of a (T, c) sample mask, or None."""
    hit = np.argwhere(mask)
    return (float(t[hit[0, 0]]), int(hit[0, 1])) if len(hit) else None


def _first_failure(
    setup: Setup, run: Run, dev: np.ndarray, slack: np.ndarray, sat: np.ndarray, cl: np.ndarray, whole: WholeRun
) -> List[Any]:
    """(time, text) of the first failure of each kind, at the samples or between them (every
    MuJoCo step, ``whole``)."""
    t = np.asarray(setup.plan.t, dtype=np.float64) - float(setup.plan.t[0])
    dt = setup.timestep
    out: List[Tuple[float, str]] = []
    tol = setup.opts.tracking_tolerance
    if not setup.equilibrium.converged:
        out.append((0.0, f"no static equilibrium at the start: {setup.equilibrium.reason}"))
    if run.unstable is not None:
        out.append((run.unstable[0], f"unstable simulation at t = {run.unstable[0]:.4g} s: {run.unstable[1]}"))
    if run.contacts:
        c = run.contacts[0]
        kind = type(setup.plan.obstacles[c.obstacle]).__name__
        out.append(
            (
                c.time,
                f"contact: obstacles[{c.obstacle}] ({kind}) touched {c.body} at t = {c.time:.4g} s, "
                f"depth {1e3 * c.depth:.3g} mm, normal force {c.normal_force:.3g} N",
            )
        )
    for what, mask, step_hit in (
        ("slack (0 N) where the plan needs its pull", slack, whole.first_slack),
        (f"saturated ({setup.opts.max_tension:g} N)", sat, whole.first_saturation),
    ):
        hit = _earliest(_sample_hit(t, mask), None if step_hit is None else (step_hit[0] * dt, step_hit[1]))
        if hit is not None:
            out.append((hit[0], f"{setup.tendon_label(hit[1])} {what} at t = {hit[0]:.4g} s"))
    bad = np.nonzero(dev > tol)[0]
    sample_dev = (float(t[bad[0]]), float(dev[bad[0]])) if len(bad) else None
    step_dev = None if whole.first_deviation is None else (whole.first_deviation[0] * dt, whole.first_deviation[1])
    hit = _earliest(sample_dev, step_dev)
    if hit is not None:
        out.append(
            (
                hit[0],
                f"tracking lost at t = {hit[0]:.4g} s: tip {1e3 * hit[1]:.4g} mm from the planned tip > "
                f"{1e3 * tol:.4g} mm",
            )
        )
    inside = np.argwhere(np.nan_to_num(cl, nan=np.inf) < 0.0)
    sample_pen = (float(t[inside[0, 0]]), int(inside[0, 1])) if len(inside) else None
    step_pen = (
        None if whole.first_penetration is None else (whole.first_penetration[0] * dt, whole.first_penetration[1])
    )
    hit = _earliest(sample_pen, step_pen)
    if hit is not None:
        kind = type(setup.plan.obstacles[hit[1]]).__name__
        out.append(
            (hit[0], f"clearance below 0: the backbone entered obstacles[{hit[1]}] ({kind}) at t = {hit[0]:.4g} s")
        )
    # by time; at equal times in the order above (a contact or a slack tendon explains a
    # tracking error, not the other way round)
    return sorted(out, key=lambda x: x[0])


def _worst(
    sample: np.ndarray, t: np.ndarray, step_value: float, step_time: float, largest: bool
) -> Tuple[float, float]:
    """The worst of the samples' values (at times ``t``) and the steps' worst (value, time)."""
    pairs = [(step_value, step_time)] if np.isfinite(step_value) else []
    if len(sample) and np.any(np.isfinite(sample)):
        k = int(np.nanargmax(sample) if largest else np.nanargmin(sample))
        pairs.append((float(sample[k]), float(t[k])))
    if not pairs:
        return (math.nan, math.nan) if largest else (math.inf, math.nan)
    return max(pairs, key=lambda p: p[0]) if largest else min(pairs, key=lambda p: p[0])


def finish(setup: Setup, run: Run) -> ExecutionReport:
    """The :class:`ExecutionReport` of a run: deviations, clearance and the verdict."""
    plan = setup.plan
    tips = run.frames[:, -1, :3, 3]
    dev = np.linalg.norm(tips - setup.planned_tips, axis=1)
    final_tip = run.final_frames[-1, :3, 3]
    final_dev = float(np.linalg.norm(final_tip - setup.planned_tips[-1]))
    obs_cl = clearance(setup.polyline(run.frames), setup.piece_radii, plan.obstacles)
    cl = np.min(obs_cl, axis=1) if plan.obstacles else np.full(len(dev), math.inf)
    tens = run.tensions
    slack = tens <= 0.0
    sat = tens >= setup.opts.max_tension * (1.0 - 1e-12)
    whole = whole_run(setup, run)
    failures = _first_failure(setup, run, np.nan_to_num(dev, nan=np.inf), slack & setup.needed, sat, obs_cl, whole)
    max_dev = float(np.max(dev)) if np.all(np.isfinite(dev)) else math.nan
    t_rel = np.asarray(plan.t, dtype=np.float64) - float(plan.t[0])
    worst_dev, worst_dev_t = _worst(dev, t_rel, whole.worst_tip_deviation, whole.worst_tip_deviation_time, True)
    min_cl, min_cl_t = _worst(cl, t_rel, whole.min_clearance, whole.min_clearance_time, False)
    if failures:
        success, reason = False, failures[0][1]
        if len(failures) > 1:
            reason += f" (and {len(failures) - 1} later failure{'s' if len(failures) > 2 else ''})"
    else:
        success = True
        clear = f", clearance ≥ {1e3 * min_cl:.4g} mm (t = {min_cl_t:.4g} s)" if plan.obstacles else ""
        reason = (
            f"tracked within {1e3 * setup.opts.tracking_tolerance:.4g} mm at every MuJoCo step of the plan's "
            f"{whole.steps_tracked} (largest {1e3 * worst_dev:.4g} mm at t = {worst_dev_t:.4g} s; "
            f"{1e3 * max_dev:.4g} mm at the {len(dev)} samples), no contact, no slack or saturated tendon{clear}; "
            f"{1e3 * final_dev:.4g} mm after settling {setup.opts.settle:g} s"
        )
    wall = time.perf_counter() - setup.wall0
    sim_time = len(setup.ctrl) * setup.timestep
    return ExecutionReport(
        success=success,
        reason=reason,
        actuation=setup.actuation,
        t=np.array(plan.t, dtype=np.float64),
        tip_position=tips,
        planned_tip_position=np.array(setup.planned_tips),
        tip_deviation=dev,
        disk_frames=run.frames,
        tendon_lengths=run.tendon_lengths,
        target_tendon_lengths=np.array(setup.target_lengths),
        tensions=tens,
        feedforward_tensions=np.array(setup.feedforward),
        slack=slack,
        saturated=sat,
        clearance=cl,
        obstacle_clearance=obs_cl,
        plan_clearance=np.array(plan.clearance, dtype=np.float64),
        contacts=run.contacts,
        max_tip_deviation=max_dev,
        worst_tip_deviation=worst_dev,
        worst_tip_deviation_time=worst_dev_t,
        min_clearance=min_cl,
        min_clearance_time=min_cl_t,
        steps_checked=whole.steps,
        final_tip_position=np.array(final_tip),
        final_tip_deviation=final_dev,
        final_tensions=np.array(run.final_tensions),
        final_disk_frames=np.array(run.final_frames),
        unstable=run.unstable,
        xml=setup.xml,
        initial_qpos=np.array(setup.initial_qpos),
        initial_qvel=np.array(setup.initial_qvel),
        ctrl=setup.ctrl,
        sample_steps=np.array(setup.sample_steps),
        timestep=setup.timestep,
        omega_max=setup.omega,
        tracking_tolerance=setup.opts.tracking_tolerance,
        settle=setup.opts.settle,
        pretension=float(setup.opts.pretension or 0.0),
        max_tension=setup.opts.max_tension,
        kp=np.array(setup.kp),
        kv=np.array(setup.kv),
        initial_equilibrium=setup.equilibrium.reason,
        wall_time=wall,
        loop_time=run.loop_time,
        real_time_factor=sim_time / run.loop_time if run.loop_time > 0 else math.inf,
        plan=plan,
    )
