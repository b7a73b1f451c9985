"""tdcr.mujoco.execute and MujocoModelMap.execute: a plan run through MuJoCo.

Checked against things the executor does not compute itself: a replay with plain mj_step,
tip deviations and clearances recomputed from the reported disk frames by sampling, MuJoCo's
own data.contact, tdcr.statics of the settled tensions, and the convergence of the dynamic lag
as the same plan is run slower.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import tdcr
from tdcr.mujoco import ExecutionReport, execute, from_model
from tdcr.statics import statics

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_mujoco_import import build

DISKS = 4
MASS = 5e-3
EI = 0.01


def _robot() -> tdcr.Robot:
    return tdcr.Robot(
        [tdcr.Segment(0.08, 0.005, disks=DISKS, radius=0.007), tdcr.Segment(0.08, 0.004, disks=DISKS, radius=0.006)]
    )


def _plan(robot, obstacles=(), samples=21, dt=0.01, move=(0.0, 0.012, -0.004), q0=(6.0, 0.0, 6.0, 0.6)):
    q0 = np.asarray(q0)
    tip0 = robot.forward(q0)[-1, :3, 3]
    s = np.linspace(0.0, 1.0, samples)
    s = 10 * s**3 - 15 * s**4 + 6 * s**5
    plan = tdcr.plan_dcm(robot, q0, tip0 + np.outer(s, move), dt=dt, obstacles=obstacles)
    assert plan.success, plan.reason
    return plan


@pytest.fixture(scope="module")
def robot():
    return _robot()


@pytest.fixture(scope="module")
def plan(robot):
    return _plan(robot)


@pytest.fixture(scope="module")
def obstacle_plan(robot):
    obs = (
        tdcr.Sphere([-0.03, 0.0, 0.06], 0.01),
        tdcr.Capsule([0.05, -0.03, 0.02], [0.05, 0.03, 0.03], 0.005),
        tdcr.Box([0.0, 0.04, 0.1], [0.01, 0.005, 0.02]),
    )
    return _plan(robot, obs)


def _replay(report: ExecutionReport, on_step=None):
    """Plain MuJoCo: the report's xml, initial state and ctrl rows; tip and frames at samples."""
    model = mujoco.MjModel.from_xml_string(report.xml)
    data = mujoco.MjData(model)
    data.qpos[:] = report.initial_qpos
    data.qvel[:] = report.initial_qvel
    last = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"disk_2_{DISKS}")
    want = {int(s): k for k, s in enumerate(report.sample_steps)}
    tips = np.zeros((len(report.sample_steps), 3))

    def sample(step):
        if step in want:
            d = copy.copy(data)
            mujoco.mj_kinematics(model, d)
            tips[want[step]] = d.xpos[last]

    sample(0)
    for i, row in enumerate(report.ctrl):
        data.ctrl[:] = row
        mujoco.mj_step(model, data)
        if on_step is not None:
            on_step(model, data, i)
        sample(i + 1)
    return tips


@pytest.mark.parametrize("actuation", ["length", "tension"])
def test_replay_reproduces_the_tip_positions(plan, actuation):
    r = execute(plan, actuation=actuation, disks_per_segment=DISKS, disk_mass=MASS, gravity=[0, 0, -9.81], settle=0.1)
    assert r.ctrl.shape == (int(r.sample_steps[-1]) + round(0.1 / r.timestep), plan.robot.n_tendons)
    tips = _replay(r)
    assert np.max(np.abs(tips - r.tip_position)) <= 1e-9
    assert np.all(r.tensions >= 0.0) and np.all(r.final_tensions >= 0.0)
    assert not r.tip_position.flags.writeable and not r.ctrl.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.success = False  # type: ignore[misc]


def _sampled_distance(obstacle, pts):
    """Signed distance of points (N, 3) to an obstacle, by its own closed form per point."""
    if isinstance(obstacle, tdcr.Sphere):
        return np.linalg.norm(pts - obstacle.center, axis=1) - obstacle.radius
    if isinstance(obstacle, tdcr.Capsule):
        e = obstacle.b - obstacle.a
        u = np.clip((pts - obstacle.a) @ e / (e @ e), 0.0, 1.0)
        return np.linalg.norm(pts - (obstacle.a + u[:, None] * e), axis=1) - obstacle.radius
    local = (pts - obstacle.center) @ obstacle.rotation
    q = np.abs(local) - obstacle.half_extents
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return np.where(np.all(q <= 0, axis=1), q.max(axis=1), outside)


def test_deviation_and_clearance_equal_a_recomputation_from_the_disk_frames(robot, obstacle_plan):
    r = execute(obstacle_plan, disks_per_segment=DISKS, disk_mass=MASS, gravity=[0, 0, -9.81], settle=0.05)
    tips_planned = np.asarray(robot.forward(obstacle_plan.q_kappa_phi()))[:, -1, :3, 3]
    dev = np.linalg.norm(r.disk_frames[:, -1, :3, 3] - tips_planned, axis=1)
    np.testing.assert_allclose(r.tip_deviation, dev, rtol=0, atol=1e-15)
    assert r.max_tip_deviation == pytest.approx(dev.max(), abs=1e-15)
    # the backbone: every disk origin, the joint ds/2 along its z axis, the next disk
    ds = np.repeat([s.length / DISKS for s in robot.segments], DISKS)
    outer = np.repeat([s.radius for s in robot.segments], DISKS)
    u = np.linspace(0.0, 1.0, 401)[:, None]
    for k in range(len(r.t)):
        p = r.disk_frames[k, :, :3, 3]
        joint = p[:-1] + 0.5 * ds[:, None] * r.disk_frames[k, :-1, :3, 2]
        for o, obstacle in enumerate(obstacle_plan.obstacles):
            best = math.inf
            for a, b, rad in [(p[i], joint[i], outer[i]) for i in range(len(ds))] + [
                (joint[i], p[i + 1], outer[i]) for i in range(len(ds))
            ]:
                best = min(best, float(_sampled_distance(obstacle, a + u * (b - a)).min()) - rad)
            assert r.obstacle_clearance[k, o] == pytest.approx(best, abs=1e-8)
    np.testing.assert_array_equal(r.clearance, r.obstacle_clearance.min(axis=1))
    np.testing.assert_array_equal(r.plan_clearance, obstacle_plan.clearance)
    assert np.all(r.clearance > 0.0) and r.contacts == ()
    # the whole run contains the samples, and a densely sampled plan moves little between them
    assert r.worst_tip_deviation >= r.max_tip_deviation
    assert r.min_clearance <= r.clearance.min() and r.min_clearance > r.clearance.min() - 1e-3
    assert r.steps_checked == len(r.ctrl)


def test_slower_plans_lag_less_and_settle_on_statics(robot, plan):
    reports = {}
    for scale in (2, 4, 8):
        slow = dataclasses.replace(plan, t=plan.t * scale)
        reports[scale] = execute(slow, actuation="tension", disks_per_segment=DISKS, disk_mass=MASS, settle=1.5)
    lag = {k: r.max_tip_deviation - r.final_tip_deviation for k, r in reports.items()}
    assert lag[2] > lag[4] > lag[8] > 0.0, lag
    assert lag[8] < 0.5 * lag[2], lag
    for r in reports.values():
        st = statics(robot, r.final_tensions, disks_per_segment=DISKS, bending_stiffness=EI, disk_mass=MASS)
        assert st.converged, st.reason
        expected = float(np.linalg.norm(st.tip_pose[:3, 3] - r.planned_tip_position[-1]))
        assert r.final_tip_deviation == pytest.approx(expected, abs=1e-6)
        assert r.success, r.reason


def _contact_plan(robot):
    """The arm bends toward +x; a sphere sits on its −x side, 1 mm from segment 1's backbone
    (minus the outer radius) when planned; gravity along −x sags the arm into it."""
    plan = _plan(robot, q0=(4.0, 0.0, 4.0, 0.0), move=(0.0, 0.004, 0.0))
    pts = np.asarray(robot.backbone(plan.q_kappa_phi()[0], 200))
    radius, gap = 0.01, 0.001
    z = 0.04
    x = float(np.interp(z, pts[:200, 2], pts[:200, 0]))
    sphere = tdcr.Sphere([x - radius - robot.segments[0].radius - gap, 0.0, z], radius)
    planned = tdcr.plan_dcm(
        robot,
        plan.q_kappa_phi()[0],
        np.asarray(robot.forward(plan.q_kappa_phi()))[:, -1, :3, 3],
        dt=0.01,
        obstacles=(sphere,),
    )
    return planned


def test_a_plan_sagging_into_an_obstacle_reports_the_contact(robot):
    plan = _contact_plan(robot)
    assert plan.success and 0.0005 < plan.min_clearance < 0.0015, (plan.reason, plan.min_clearance)
    r = execute(plan, disks_per_segment=DISKS, disk_mass=0.01, gravity=[-9.81, 0, 0], settle=0.05)
    assert not r.success
    assert r.contacts and r.contacts[0].obstacle == 0 and r.contacts[0].body.startswith("disk_1_")
    assert r.reason.startswith("contact: obstacles[0] (Sphere) touched disk_1_"), r.reason
    assert r.contacts[0].depth > 0.0 and r.contacts[0].normal_force > 0.0
    assert np.nanmin(r.clearance) < 0.0  # the simulated backbone penetrates where MuJoCo touches
    seen = []
    sphere_geom = []

    def on_step(model, data, i):
        if not sphere_geom:
            sphere_geom.append(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_0"))
        for c in data.contact[: data.ncon]:
            if sphere_geom[0] in (int(c.geom[0]), int(c.geom[1])):
                seen.append(i * model.opt.timestep)

    _replay(r, on_step)
    assert seen and seen[0] == pytest.approx(r.contacts[0].time, abs=1e-12)


def test_without_gravity_the_same_plan_does_not_touch(robot):
    plan = _contact_plan(robot)
    r = execute(plan, disks_per_segment=DISKS, disk_mass=0.01, settle=0.05, actuation="tension")
    assert r.contacts == (), r.contacts
    assert np.all(r.clearance > 0.0)


def test_bad_input_is_named(robot, plan):
    other = tdcr.Robot([tdcr.Segment(0.1, 0.005), tdcr.Segment(0.1, 0.004)])
    cases = [
        (dict(timestep=-1e-4), ValueError, "timestep"),
        (dict(settle=-1.0), ValueError, "settle"),
        (dict(actuation="force"), ValueError, "actuation"),
        (dict(gravity=[0.0, math.nan, -9.81]), ValueError, "gravity"),
        (dict(gravity=[0.0, math.inf, -9.81]), ValueError, "gravity"),
        (dict(gravity=[0.0, -9.81]), ValueError, "gravity"),
        (dict(tracking_tolerance=0.0), ValueError, "tracking_tolerance"),
        (dict(pretension=-1.0), ValueError, "pretension"),
        (dict(timestep=0.02), ValueError, "timestep"),
    ]
    for kwargs, exc, name in cases:
        with pytest.raises(exc, match=name):
            execute(plan, disks_per_segment=DISKS, **kwargs)
    with pytest.raises(TypeError, match="plan"):
        execute("not a plan")
    fx = build("2seg-3t-4t")
    mp = from_model(mujoco.MjModel.from_xml_string(fx.xml))
    with pytest.raises(ValueError, match="plan: made on another robot"):
        mp.execute(plan, source=fx.xml)
    other_plan = _plan(other)
    with pytest.raises(ValueError, match="plan: made on another robot"):
        mp.execute(other_plan, source=fx.xml)


def _map_plan(mp):
    return _plan(mp.robot, q0=(3.0, 0.2, 3.0, 0.5), move=(0.0, 0.006, -0.002))


@pytest.mark.parametrize("kind", ["motor", "position"])
def test_imported_model_executes_with_its_own_actuators(kind):
    fx = build("2seg-3t-4t")
    xml = fx.xml
    if kind == "position":
        xml = xml.replace('<motor name="a', '<position kp="200000" dampratio="1" forcerange="-100 0" name="a')
        xml = xml.replace(' gear="1" ctrlrange="-100 0"', "")
    model = mujoco.MjModel.from_xml_string(xml)
    mp = from_model(model)
    assert set(mp.actuator_kinds) == {kind}
    plan = _map_plan(mp)
    sphere = tdcr.Sphere([0.06, 0.0, 0.12], 0.01)
    plan = dataclasses.replace(plan, obstacles=(sphere,))
    r = mp.execute(plan, source=xml, settle=0.3)
    assert np.all(r.tensions >= -1e-12)
    # the whole run's values in the base plane's frame, as the samples'
    assert r.worst_tip_deviation >= r.max_tip_deviation and r.worst_tip_deviation < r.max_tip_deviation + 1e-3
    assert r.min_clearance <= r.clearance.min() and r.min_clearance > r.clearance.min() - 1e-3
    # the model copy holds the obstacle where the base plane's frame puts it
    m2 = mujoco.MjModel.from_xml_string(r.xml)
    g = mujoco.mj_name2id(m2, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_0")
    d0 = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d0)
    base = np.eye(4)
    base[:3, :3] = d0.xmat[mp.base_body].reshape(3, 3)
    base[:3, 3] = d0.xpos[mp.base_body]
    base = base @ mp.plane_offsets[0]
    np.testing.assert_allclose(m2.geom_pos[g], base[:3, :3] @ sphere.center + base[:3, 3], atol=1e-12)
    assert model.ngeom == m2.ngeom - 1  # the map's own model is not changed
    if kind == "motor":
        # ctrl = tension / sign, in the map's tendon order
        sign = np.asarray(mp.actuator_signs)
        np.testing.assert_allclose(r.ctrl[-1][list(mp.actuator_ids)] * sign, r.feedforward_tensions[-1], rtol=1e-12)
        np.testing.assert_allclose(r.final_tensions, r.feedforward_tensions[-1], rtol=1e-9)
    else:
        np.testing.assert_allclose(r.ctrl[-1][list(mp.actuator_ids)], r.target_tendon_lengths[-1], rtol=1e-12)
    assert r.final_tip_deviation < 1e-3, r.final_tip_deviation
    tips = np.asarray(mp.robot.forward(plan.q_kappa_phi()))[:, -1, :3, 3]
    np.testing.assert_allclose(r.planned_tip_position, tips)


def test_imported_model_that_cannot_realise_the_plan_is_refused():
    fx = build("2seg-3t-4t")
    xml = fx.xml.replace('<motor name="a0_0" tendon="t0_0" gear="1" ctrlrange="-100 0"/>', "")
    mp = from_model(mujoco.MjModel.from_xml_string(xml))
    plan = _map_plan(mp)
    with pytest.raises(ValueError, match="has no actuator"):
        mp.execute(plan, source=xml)
    weak = fx.xml.replace('ctrlrange="-100 0"', 'ctrlrange="-0.001 0"')
    mp = from_model(mujoco.MjModel.from_xml_string(weak))
    with pytest.raises(ValueError, match="ctrlrange"):
        mp.execute(plan, source=weak)


def test_plot_draws_backbones_deviation_and_clearance(robot, obstacle_plan):
    import matplotlib

    matplotlib.use("Agg")
    r = execute(obstacle_plan, disks_per_segment=DISKS, disk_mass=MASS, settle=0.0)
    out = r.plot(n_snapshots=2)
    assert len(out["ax3d"].lines) == 4 and len(out["axes"]) == 2
    np.testing.assert_allclose(out["axes"][0].lines[0].get_ydata(), 1e3 * r.tip_deviation)
    np.testing.assert_allclose(out["axes"][1].lines[0].get_ydata(), 1e3 * r.clearance)


def test_a_timestep_far_beyond_the_stability_limit_is_reported_unstable(plan):
    r = execute(plan, disks_per_segment=DISKS, disk_mass=MASS, timestep=5e-3, settle=0.0, progress=True)
    assert r.timestep == 5e-3 and r.timestep * r.omega_max > 2.0
    assert not r.success and r.unstable is not None
    # the first failure in time is named (the arm flails before it blows up); the instability
    # is recorded with its own reason
    assert "blew up" in r.unstable[1] or "mjWARN_BADQACC" in r.unstable[1] or "finite" in r.unstable[1]
    assert "later failure" in r.reason, r.reason
    k = int(np.searchsorted(r.sample_steps * r.timestep, r.unstable[0]))
    assert np.all(np.isnan(r.tip_position[k:])) and np.all(np.isfinite(r.tip_position[:k]))
    assert math.isnan(r.max_tip_deviation)
    assert "ExecutionReport(success=False" in repr(r)


def test_obstacles_touch_only_the_disks():
    # an imported model with contact off and colliding defaults (contype = conaffinity = 1):
    # with obstacles, its own links still never touch each other, and only disks touch them
    fx = build("2seg-3t-4t")
    mp = from_model(mujoco.MjModel.from_xml_string(fx.xml))
    plan = dataclasses.replace(_map_plan(mp), obstacles=(tdcr.Sphere([0.5, 0.5, 0.5], 0.01),))
    r = mp.execute(plan, source=fx.xml, settle=0.0)
    m2 = mujoco.MjModel.from_xml_string(r.xml)
    assert not (m2.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT)
    ob = mujoco.mj_name2id(m2, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_0")
    chain = set(mp.disk_bodies[1:])
    for g in range(m2.ngeom):
        if g == ob:
            continue
        for h in range(m2.ngeom):
            if h == g:
                continue
            touch = (m2.geom_contype[g] & m2.geom_conaffinity[h]) or (m2.geom_contype[h] & m2.geom_conaffinity[g])
            expected = ob in (g, h) and int(m2.geom_bodyid[g if h == ob else h]) in chain
            assert bool(touch) == expected, (g, h)


@pytest.mark.parametrize("gravity", [None, [0.0, 0.0, -9.81]])
def test_tension_feedforward_models_the_torsion_hinges_mujoco_simulates(robot, gravity):
    """With ``torsion_stiffness`` the chain's joints are hinge triples (finite GJ), and the
    feed-forward's statics must model them as MuJoCo does: MuJoCo's own equilibrium under the
    last sample's feed-forward tensions lands where that statics put it, 0.07–0.21 mm from the
    planned tip (the twist the tendons cannot undo). A statics of ball joints (GJ = EI) put it
    0.78–0.92 mm away."""
    from tdcr.mujoco.chain import MujocoChain

    plan = _plan(robot, move=(0.006, 0.012, -0.004), q0=(6.0, 0.3, 6.0, 2.0))
    gj = 0.3 * EI
    r = execute(
        plan, actuation="tension", disks_per_segment=DISKS, bending_stiffness=EI, disk_mass=MASS,
        settle=0.05, torsion_stiffness=gj, gravity=gravity,
    )  # fmt: skip
    chain = MujocoChain(robot, DISKS, EI, "tension", gravity or False, disk_mass=MASS, torsion_stiffness=gj)
    res, _ = chain.solve(tensions=r.feedforward_tensions[-1])
    assert res.converged, res.reason
    tip = chain.data.xpos[chain.model_map.disk_bodies[-1]]
    assert np.linalg.norm(tip - r.planned_tip_position[-1]) < 0.3e-3
