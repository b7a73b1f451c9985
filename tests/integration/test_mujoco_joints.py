"""Hinge-jointed MuJoCo models (the opencr-mujoco layout of the import fixtures): statics models
their joints, so ``compare``'s prediction is MuJoCo's equilibrium; the refit is exact on states
that are disk chains; position servos, termination sites and an explicit base body are read.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from test_mujoco_import import build, external_model

import tdcr
from tdcr.mujoco import MujocoChain, from_model
from tdcr.mujoco._qpos import xyz_angles as _xyz_angles

HINGED = ["1seg-3t", "1seg-4t-rot", "2seg-3t-4t", "3seg-triples", "3seg-rotated-base"]


def _settle(mp, model, tensions):
    data = mujoco.MjData(model)
    res = mp.solve(tensions, data=data)
    assert res.converged, res.reason
    return data, mp.compare(data, equilibrium=res)


def _pulls(n, seed):
    """Every tendon pulled with its own tension: each segment bends its own way (out of the
    plane of the others), which loads the joints in torsion."""
    return np.random.default_rng(seed).uniform(0.05, 1.0, n) * (np.arange(n) % 3 != 1)


@pytest.mark.parametrize("name", HINGED)
@pytest.mark.parametrize("gravity", [0.0, 9.81])
def test_hinge_models_are_predicted_by_statics(name, gravity):
    model = mujoco.MjModel.from_xml_string(build(name, gravity=gravity, mass=2e-3).xml)
    mp = from_model(model)
    for seed in range(2):
        _, rep = _settle(mp, model, _pulls(mp.robot.n_tendons, seed))
        assert rep.prediction.startswith("disk-chain statics (tdcr.statics), hinge joints"), rep.prediction
        assert rep.statics is not None and rep.statics.converged
        assert rep.predicted_tip_position_error <= 1e-6, rep.predicted_tip_position_error
        assert rep.predicted_max_disk_position_error <= 1e-6
        # the frames too: the chain's twist is modelled
        assert rep.predicted_tip_rotation_error <= 1e-6


def test_hinge_pair_x_then_minus_y_and_uneven_stiffness():
    # opencr-mujoco's pair: x then −y; different stiffness per segment
    fx = external_model(
        [5, 4], [0.02, 0.02], [0.01, 0.007], [3, 4], rotation=[0.0, 0.7], axes=("1 0 0", "0 -1 0"), stiffness=[0.4, 0.7]
    )
    model = mujoco.MjModel.from_xml_string(fx.xml)
    mp = from_model(model)
    _, rep = _settle(mp, model, np.array([0.0, 0.8, 0.3, 0.0, 0.5, 0.0, 0.9]))
    assert rep.predicted_tip_position_error <= 1e-6, rep.prediction
    # a ball chain of the same EI is millimetres off out of plane: the joint type matters
    res = tdcr.statics.statics(
        mp.robot,
        [0.0, 0.8, 0.3, 0.0, 0.5, 0.0, 0.9],
        bending_stiffness=list(mp.bending_stiffness),
        disk_mass=0.0,
    )
    ball_err = np.linalg.norm(np.asarray(res.tip_pose)[:3, 3] - rep.disk_frames[-1, :3, 3])
    assert ball_err > 100 * rep.predicted_tip_position_error


def test_tdcr_hinge_triples_are_predicted_by_statics():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01, disks=6)
    chain = MujocoChain(robot, torsion_stiffness=0.004)
    for t in ([1.0, 0, 0, 0, 0.5, 0], [0.3, 0.0, 0.0, 0.0, 0.0, 0.8]):
        rep = chain.compare(tensions=t)
        assert rep.converged, rep.reason
        assert rep.prediction.startswith("disk-chain statics (tdcr.statics), hinge joints")
        assert rep.predicted_tip_position_error <= 1e-6


def test_statics_hinge_joints_helper_matches_explicit_rows():
    robot = tdcr.Robot.uniform(2, 0.1, 0.008, disks=4)
    t = [0.5, 0.0, 0.2, 0.0, 0.4, 0.0]
    j = tdcr.statics.hinge_joints(robot, "triple", bending_stiffness=0.02, torsion_stiffness=0.01)
    assert len(j) == 8 and np.allclose(j[0], [[1, 0, 0, 0.8], [0, 1, 0, 0.8], [0, 0, 1, 0.4]])
    a = tdcr.statics.statics(robot, t, bending_stiffness=0.02, joints=j)
    b = tdcr.statics.statics(robot, t, bending_stiffness=0.02, joints=[np.asarray(x).tolist() for x in j])
    assert a.converged and np.array_equal(a.disk_frames, b.disk_frames)
    with pytest.raises(ValueError, match=r"joints: expected 8 entries"):
        tdcr.statics.statics(robot, t, joints=j[:3])
    with pytest.raises(ValueError, match=r"joints\[2\]: expected shape \(h, 4\)"):
        tdcr.statics.statics(robot, t, joints=j[:2] + [[1.0, 0.0]] + j[3:])
    with pytest.raises(ValueError, match=r"kind: expected 'universal' or 'triple'"):
        tdcr.statics.hinge_joints(robot, "ball")
    with pytest.raises(ValueError, match=r"torsion_stiffness: a hinge triple needs GJ"):
        tdcr.statics.hinge_joints(robot, "triple")
    u = tdcr.statics.hinge_joints(robot, bending_stiffness=0.02)
    assert np.allclose(u[5], [[1, 0, 0, 0.8], [0, 1, 0, 0.8]])
    # universal joints under an in-plane pull (tendon 0 on +x, bending about y): the ball chain
    ball = tdcr.statics.statics(robot, [0.5, 0, 0, 0, 0, 0], bending_stiffness=0.02)
    pair = tdcr.statics.statics(robot, [0.5, 0, 0, 0, 0, 0], bending_stiffness=0.02, joints=u)
    np.testing.assert_allclose(pair.disk_frames, ball.disk_frames, atol=1e-12)
    bad = [np.array(x) for x in j]
    bad[1][0, 3] = -1.0
    with pytest.raises(ValueError, match=r"joints: joint 1: .*stiffness ≥ 0"):
        tdcr.statics.statics(robot, t, joints=bad)


def test_unrepresentable_model_falls_back_with_the_reason_first():
    model = mujoco.MjModel.from_xml_string(build("2seg-uneven").xml)
    mp = from_model(model)
    _, rep = _settle(mp, model, _pulls(mp.robot.n_tendons, 0))
    assert rep.prediction.startswith("κ = M/EI (fallback: uneven")
    assert rep.summary().splitlines()[0].startswith("prediction: κ = M/EI (fallback: uneven")
    assert repr(rep).startswith("ComparisonReport(prediction=") and repr(rep)[29:].startswith(
        "κ = M/EI (fallback: uneven"
    )


# --- the refit: exact on a state that is a disk chain ------------------------------------------


def _exact_chain_qpos(mp, model, q):
    """qpos of the hinge-triple fixture that makes every joint the constant-curvature bend."""
    qpos = np.array(model.qpos0)
    seg_of = np.searchsorted(np.asarray(mp.segment_end_disks), np.arange(1, len(mp.disk_bodies)))
    s = mp.disk_positions
    for k, (jids, _, _) in enumerate(mp.bending_joints):
        i = seg_of[k]
        half = 0.5 * q[2 * i] * (s[k + 1] - s[k])
        psi = q[2 * i + 1]
        quat = [math.cos(half), -math.sin(half) * math.sin(psi), math.sin(half) * math.cos(psi), 0.0]
        for j, th in zip(jids, _xyz_angles(quat)):
            qpos[model.jnt_qposadr[j]] = th
    return qpos


@pytest.mark.parametrize("q", [[3.0, 0.4, 5.0, -1.0, 4.0, 2.0], [12.0, -2.0, 0.5, 1.0, 8.0, 0.0]])
def test_refit_is_exact_on_an_exact_disk_chain_state(q):
    model = mujoco.MjModel.from_xml_string(build("3seg-triples").xml)
    mp = from_model(model)
    data = mujoco.MjData(model)
    data.qpos[:] = _exact_chain_qpos(mp, model, np.array(q))
    mujoco.mj_forward(model, data)
    rep = mp.compare(data)
    np.testing.assert_allclose(rep.q_refit, q, atol=1e-9)
    assert rep.refit_tip_position_error <= 1e-9
    assert rep.refit_max_disk_position_error <= 1e-9 and rep.refit_tip_rotation_error <= 1e-9
    assert "disk law" in rep.refit_assumption


@pytest.mark.parametrize("links", [[8], [5, 4]])
def test_refit_is_exact_on_a_ball_chain_equilibrium(links):
    m = len(links)
    fx = external_model(links, [0.02] * m, [0.01, 0.007][:m], [3, 4][:m], rotation=[0.0, 0.9][:m], ball=True)
    model = mujoco.MjModel.from_xml_string(fx.xml)
    mp = from_model(model)
    t = np.zeros(mp.robot.n_tendons)
    t[-2] = 0.6  # a tendon of the last segment: every segment a constant-curvature chain
    _, rep = _settle(mp, model, t)
    assert rep.prediction == "disk-chain statics (tdcr.statics), no gravity"
    assert rep.predicted_tip_position_error <= 1e-6
    assert rep.refit_tip_position_error <= 1e-9, rep.refit_tip_position_error
    assert rep.refit_max_disk_position_error <= 1e-9


def test_refit_says_what_it_assumed_on_hinge_pairs():
    model = mujoco.MjModel.from_xml_string(build("2seg-3t-4t").xml)
    mp = from_model(model)
    _, rep = _settle(mp, model, _pulls(mp.robot.n_tendons, 1))
    assert "this model differs: its joints are hinges (2 per plane interval)" in rep.refit_assumption
    assert rep.refit_assumption in rep.summary()


# --- position servos, termination sites, an explicit base ------------------------------------


def test_solve_lengths_on_position_servos():
    motors = mujoco.MjModel.from_xml_string(build("2seg-3t-4t").xml)
    mp_m = from_model(motors)
    t = _pulls(mp_m.robot.n_tendons, 3)
    d_m, _ = _settle(mp_m, motors, t)
    target = np.asarray(d_m.ten_length)[list(mp_m.tendon_ids)]
    servos = mujoco.MjModel.from_xml_string(build("2seg-3t-4t", actuator="position").xml)
    mp = from_model(servos)
    assert set(mp.actuator_kinds) == {"position"}
    with pytest.raises(ValueError, match=r"tensions: tdcr tendon 0 .* no motor \(position\)"):
        mp.solve(t)
    data = mujoco.MjData(servos)
    res = mp.solve(lengths=target, data=data)
    assert res.converged, res.reason
    got = np.asarray(data.ten_length)[list(mp.tendon_ids)]
    assert np.max(np.abs(got - target)) < 1e-4
    rep = mp.compare(data, equilibrium=res)
    assert rep.actuation == "length" and rep.converged
    # the servos pull with the motors' tensions, within their settling offset kp·Δ
    np.testing.assert_allclose(rep.tensions, t, atol=1e5 * 1e-4)
    # an infeasible target (every tendon much shorter) is not reported converged
    res = mp.solve(lengths=target - 0.01, data=mujoco.MjData(servos))
    assert not res.converged
    with pytest.raises(ValueError, match=r"lengths: expected shape \(7,\)"):
        mp.solve(lengths=target[:3])
    with pytest.raises(ValueError, match=r"lengths: tdcr tendon 0 .* no position servo \(motor\)"):
        mp_m.solve(lengths=target)
    with pytest.raises(ValueError, match="exactly one"):
        mp.solve(t, lengths=target)


def test_termination_site_on_the_last_link_is_accepted():
    plain = mujoco.MjModel.from_xml_string(build("2seg-3t-4t").xml)
    ended = mujoco.MjModel.from_xml_string(build("2seg-3t-4t", termination=True).xml)
    a, b = from_model(plain), from_model(ended)
    assert [s.disks for s in a.robot.segments] == [s.disks for s in b.robot.segments]
    assert all(len(x) == 1 for x in b.termination_sites) and a.termination_sites == ((),) * 7
    t = _pulls(a.robot.n_tendons, 2)
    _, ra = _settle(a, plain, t)
    _, rb = _settle(b, ended, t)
    # the rigid chord to the termination site adds half a link to ten_length and no wrench
    np.testing.assert_allclose(rb.disk_frames, ra.disk_frames, atol=1e-9)
    np.testing.assert_allclose(rb.tendon_lengths - ra.tendon_lengths, 0.01, atol=1e-12)
    assert rb.predicted_tip_position_error <= 1e-6
    # a second site mid-chain is still refused
    xml = build("1seg-3t").xml.replace('<site site="s0_0_3"/>', '<site site="s0_0_3"/><site site="s0_1_3"/>')
    with pytest.raises(ValueError, match=r"has two sites on body .*link_3"):
        from_model(mujoco.MjModel.from_xml_string(xml))


def test_explicit_base_body_works_where_the_default_does():
    model = mujoco.MjModel.from_xml_string(build("2seg-3t-4t", base_wrapper=True).xml)
    default = from_model(model)
    for base in ("base", "link_0", mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")):
        mp = from_model(model, base_body=base)
        assert mp.base_body == default.base_body and mp.disk_bodies == default.disk_bodies
        assert mp.robot.segments[0].length == default.robot.segments[0].length
    with pytest.raises(ValueError, match=r"starts on .*not on the base"):
        from_model(model, base_body="link_1")
