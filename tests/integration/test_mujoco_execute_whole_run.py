"""tdcr.mujoco.execute judges the whole run, every MuJoCo step, not only the plan's samples:
the tip against the plan's tip at that time, slack and saturation of the pulls, and the
clearance of the backbone.

Checked against a replay with plain ``mj_step`` (the tip at every step, from ``qpos`` by
``mj_kinematics``) and the plan's motion between samples computed here (its q interpolated in
its own coordinates, then ``robot.forward``). The scenes are two-sample plans whose samples
are fine and whose motion in between is not: a deviation, a clearance below 0 or a saturated
pull that only the steps between the samples see.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

import tdcr
from tdcr.mujoco import execute

ROBOT = tdcr.Robot([tdcr.Segment(0.1, 0.008, disks=10, radius=0.01)])
Q0, Q1 = np.array([10.0, np.pi]), np.array([10.0, 0.0])
DURATION = 0.3
# between disks 5 and 6 of the straight chain, 8 mm off its axis: inside the backbone's 10 mm
# tube but in the gap between the disks, so no disk touches it
SPHERE = tdcr.Sphere([0.0, 0.008, 0.055], 0.0015)


def _sweep(coordinates, obstacles=()):
    """Two samples DURATION apart, the chain bent 10 /m towards −x, then towards +x: in
    curvature coordinates the motion between passes through the straight chain (as the
    interpolated tendon lengths do), in (κ, φ) it swings the bend round through +y."""
    p0 = ROBOT.forward(Q0)[-1, :3, 3]
    base = tdcr.plan_dcm(ROBOT, Q0, np.array([p0, p0]), dt=1.0)
    qk = np.stack([Q0, Q1])
    q = np.asarray(tdcr._core.to_curvature(qk)) if coordinates == "curvature" else qk
    return dataclasses.replace(
        base,
        coordinates=coordinates,
        q=q,
        t=np.array([0.0, DURATION]),
        obstacles=list(obstacles),
        tendon_lengths=np.asarray(ROBOT.tendon_lengths(qk)),
        clearance=np.full(2, 0.005),
    )


def _planned_tip(plan, x):
    """The plan's tip at fractional sample index ``x`` (q linear between samples)."""
    q = np.stack([np.interp(x, np.arange(len(plan.t)), plan.q[:, c]) for c in range(plan.q.shape[1])], axis=1)
    if plan.coordinates == "curvature":
        q = np.asarray(tdcr._core.to_kappa_phi(q))
    return np.asarray(plan.robot.forward(q))[:, -1, :3, 3]


def test_tracking_lost_between_samples_is_caught():
    # (κ, φ) plan: its tip swings round through +y while the servos' interpolated lengths
    # straighten the chain; at both samples the tip is within 1 mm
    plan = _sweep("kappa_phi")
    rep = execute(plan, settle=0.0)
    assert np.all(rep.tip_deviation < 1e-3), rep.tip_deviation
    assert rep.max_tip_deviation < 1e-3
    assert not rep.success and rep.reason.startswith("tracking lost at t = "), rep.reason
    assert rep.worst_tip_deviation > 0.04, rep.worst_tip_deviation
    assert 0.1 < rep.worst_tip_deviation_time < 0.2
    assert rep.steps_checked == len(rep.ctrl)
    # a replay with plain MuJoCo: the tip after every step, against the plan there
    model = mujoco.MjModel.from_xml_string(rep.xml)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = rep.initial_qpos, rep.initial_qvel
    tip_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "disk_1_10")
    tips = np.empty((len(rep.ctrl), 3))
    for i, row in enumerate(rep.ctrl):
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)
        tips[i] = data.xpos[tip_body]
    # the state after step i is the one at (i + 1) steps; the last sample is sample_steps[-1]
    x = np.arange(1, len(rep.ctrl) + 1) / rep.sample_steps[-1]
    dev = np.linalg.norm(tips - _planned_tip(plan, np.minimum(x, 1.0)), axis=1)
    k = int(np.argmax(dev))
    assert abs(dev[k] - rep.worst_tip_deviation) < 1e-9, (dev[k], rep.worst_tip_deviation)
    assert abs((k + 1) * rep.timestep - rep.worst_tip_deviation_time) < 1e-12


def test_clearance_below_zero_between_samples_is_caught():
    # curvature plan: the chain straightens half-way, and its tube passes through the sphere
    # that sits between two disks (no contact); at both samples the clearance is 4.6 mm
    plan = _sweep("curvature", [SPHERE])
    rep = execute(plan, settle=0.0, tracking_tolerance=0.01)
    assert np.all(rep.clearance > 0.004), rep.clearance
    assert rep.contacts == ()
    assert not rep.success and rep.reason.startswith("clearance below 0: the backbone entered obstacles[0]"), rep.reason
    assert rep.min_clearance < -0.003, rep.min_clearance
    assert 0.1 < rep.min_clearance_time < 0.2
    # the straight chain's clearance: 8 mm off axis − 1.5 mm − 10 mm
    assert abs(rep.min_clearance + 0.0035) < 2e-4
    assert rep.worst_tip_deviation < 0.01


def test_saturation_between_samples_is_caught():
    # the pull that straightens the chain half-way peaks between the samples: a max_tension
    # above the samples' pulls and below that peak saturates only there
    plan = _sweep("curvature")
    free = execute(plan, settle=0.0, tracking_tolerance=0.01)
    assert free.success, free.reason
    at_samples = float(np.max(free.tensions))
    cap = 1.02 * at_samples
    rep = execute(plan, settle=0.0, tracking_tolerance=0.01, max_tension=cap)
    assert not np.any(rep.saturated), rep.tensions
    assert not rep.success and "saturated" in rep.reason, rep.reason
    t = float(rep.reason.split("at t = ")[1].split(" s")[0])
    assert 0.0 < t < DURATION


@pytest.mark.parametrize("samples", [2, 5])
def test_a_good_run_reports_its_whole_run_worst(samples):
    # the same motion at 2 and 5 samples: the worst over the steps is at least the samples'
    plan = _sweep("curvature")
    if samples > 2:
        s = np.linspace(0.0, 1.0, samples)
        q = plan.q[0] + np.outer(s, plan.q[1] - plan.q[0])
        plan = dataclasses.replace(
            plan, q=q, t=s * DURATION, clearance=np.full(samples, 0.005),
            tendon_lengths=np.asarray(ROBOT.tendon_lengths(np.asarray(tdcr._core.to_kappa_phi(q)))),
        )  # fmt: skip
    rep = execute(plan, settle=0.0, tracking_tolerance=0.01)
    assert rep.success, rep.reason
    assert "every MuJoCo step" in rep.reason
    assert rep.worst_tip_deviation >= rep.max_tip_deviation
    assert 0.0 <= rep.worst_tip_deviation_time <= DURATION
    assert rep.min_clearance == np.inf and np.isnan(rep.min_clearance_time)
