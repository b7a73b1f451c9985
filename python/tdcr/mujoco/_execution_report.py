"""The result of :func:`tdcr.mujoco.execute`: :class:`ExecutionReport` and its plot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from .._positional import legacy_positional
from ._simulate import ContactEvent

__all__ = ["ContactEvent", "ExecutionReport"]


@dataclass(frozen=True, eq=False)
class ExecutionReport:
    """A plan run through MuJoCo (from :func:`tdcr.mujoco.execute` or
    :meth:`tdcr.mujoco.MujocoModelMap.execute`). Arrays are read-only; units SI (m, N, s).

    Verdict:
        success: True only if the start was a stable static equilibrium, the simulation stayed
            stable, no obstacle was touched, and at every MuJoCo step (not only at the samples)
            the simulated tip was within ``tracking_tolerance`` of the plan's tip at that time
            (over the plan's duration), no tendon went slack (see ``slack``) or saturated and
            the backbone's clearance was ≥ 0 (over the whole run, settle phase included).
        reason: the first failure in time, with where (``"contact: obstacles[0] touched
            disk_1_5 at t = 0.412 s, depth 0.31 mm, 0.02 N"``), or a summary of the success.

    At the plan's T samples (row k is the state ``sample_steps[k]`` MuJoCo steps in):
        t: (T,) the plan's sample times (s).
        tip_position, planned_tip_position: (T, 3) simulated end-disk origin and the plan's tip
            (``plan.robot.forward``), base frame.
        tip_deviation: (T,) their distance (m).
        disk_frames: (T, K, 4, 4) simulated disk frames (base disk first), base frame.
        tendon_lengths: (T, n_tendons) simulated base-referenced tendon lengths (m), tdcr order.
        target_tendon_lengths: (T, n_tendons) the servo references L_ref (m).
        tensions: (T, n_tendons) simulated pulls (N, ≥ 0).
        feedforward_tensions: (T, n_tendons) the feed-forward pulls (N): the pretension in
            ``"length"`` mode, statics' tensions in ``"tension"`` mode, the motors' commands for
            an imported model's motors.
        slack, saturated: (T, n_tendons) where a pull was 0 or ``max_tension``. Slack is a
            failure only where the plan needs the tendon's pull: everywhere in ``"tension"``
            mode and for motors (the feed-forward is ≥ ``pretension``), and in ``"length"``
            mode where the smallest pulls balancing the planned shape are positive (a length
            servo leaves the unloaded antagonists slack: keeping them taut takes a pretension
            above the loaded tendon's pull, which buckles a soft chain).
        clearance: (T,) smallest clearance of the simulated backbone to the obstacles (m; +inf
            without), tdcr's distance code on the polyline through the disks and joints minus
            each segment's outer radius; ``obstacle_clearance`` (T, n_obstacles) per obstacle;
            ``plan_clearance`` (T,) the plan's own.

    Over the run:
        contacts: every :class:`ContactEvent` (time, obstacle, body, depth, normal force).
        max_tip_deviation: largest ``tip_deviation`` (m), at the samples.
        worst_tip_deviation, worst_tip_deviation_time: the largest tip deviation at any MuJoCo
            step of the plan's duration (m), against the plan's tip at that step's time (q
            interpolated linearly between the samples in the plan's coordinates), and when (s,
            from the first sample); what ``success`` judges. ≥ ``max_tip_deviation``.
        min_clearance, min_clearance_time: the smallest clearance of the simulated backbone at
            any MuJoCo step of the run (m; +inf without obstacles) and when (s; NaN without);
            ≤ ``min(clearance)``.
        steps_checked: the MuJoCo steps checked (every step up to an instability).
        final_tip_position, final_tip_deviation, final_tensions, final_disk_frames: after
            holding the last sample's controls for ``settle`` s.
        unstable: None, or (time, why) of the first sample where the state was NaN, reset by
            MuJoCo or blown up; later rows are NaN.

    Replay (``mujoco.MjModel.from_xml_string(xml)``, ``qpos``/``qvel`` set to ``initial_qpos``/
    ``initial_qvel``, then ``data.ctrl[:] = ctrl[i]; mj_step`` for every row i; sample k is the
    state after ``sample_steps[k]`` steps):
        xml, initial_qpos, initial_qvel, ctrl (n_steps, nu), sample_steps (T,), timestep (s),
        omega_max (rad/s, the highest natural frequency the timestep was chosen from).

    Settings and cost:
        actuation, tracking_tolerance, settle, pretension, max_tension, kp (nu,) N/m and kv
        (nu,) N·s/m of the servos (NaN for motors), initial_equilibrium (the reason of the
        start's static equilibrium), wall_time (s, the whole call), loop_time (s, the stepping
        loop), real_time_factor (simulated time / loop_time), plan (the plan executed).
    """

    success: bool
    reason: str
    actuation: str
    t: np.ndarray
    tip_position: np.ndarray
    planned_tip_position: np.ndarray
    tip_deviation: np.ndarray
    disk_frames: np.ndarray
    tendon_lengths: np.ndarray
    target_tendon_lengths: np.ndarray
    tensions: np.ndarray
    feedforward_tensions: np.ndarray
    slack: np.ndarray
    saturated: np.ndarray
    clearance: np.ndarray
    obstacle_clearance: np.ndarray
    plan_clearance: np.ndarray
    contacts: Tuple[ContactEvent, ...]
    max_tip_deviation: float
    worst_tip_deviation: float
    worst_tip_deviation_time: float
    min_clearance: float
    min_clearance_time: float
    steps_checked: int
    final_tip_position: np.ndarray
    final_tip_deviation: float
    final_tensions: np.ndarray
    final_disk_frames: np.ndarray
    unstable: Optional[Tuple[float, str]]
    xml: str
    initial_qpos: np.ndarray
    initial_qvel: np.ndarray
    ctrl: np.ndarray
    sample_steps: np.ndarray
    timestep: float
    omega_max: float
    tracking_tolerance: float
    settle: float
    pretension: float
    max_tension: float
    kp: np.ndarray
    kv: np.ndarray
    initial_equilibrium: str
    wall_time: float
    loop_time: float
    real_time_factor: float
    plan: Any

    def __post_init__(self) -> None:
        for v in self.__dict__.values():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)

    @legacy_positional(("times",))
    def plot(
        self, *, times: Optional[Sequence[float]] = None, n_snapshots: int = 3, figure: Any = None
    ) -> Dict[str, Any]:
        """Planned (solid) against simulated (dashed, with disks) backbone at ``times`` (s;
        default ``n_snapshots`` evenly spaced samples), with the obstacles, and the tip
        deviation (mm) and clearance (mm, simulated and planned) against time, in the style of
        :func:`tdcr.plot.plot_plan` and :func:`tdcr.plot.plot_metrics`. Needs matplotlib.
        Every argument is keyword-only (``report.plot(times)`` still works and warns).
        Returns a dict with the ``figure``, the 3-D axes ``ax3d`` and the ``axes`` of the panels.
        """
        from ._execution_plot import plot_execution

        return plot_execution(self, times, n_snapshots=n_snapshots, figure=figure)
