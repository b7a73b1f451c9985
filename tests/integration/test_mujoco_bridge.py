"""MujocoChain is tdcr's own MJCF read back by from_model: the chain and an independent
``from_model`` of the same compiled model agree on one state, and where the two bridges used to
differ (the qpos of hinge triples, the pull sign of a length servo, a motor's ctrlrange, a
zero-stiffness hinge chain) both now give the correct answer.

Oracles: ``Robot.disk_frames`` (the disk law the chain realises, ERRATA E7), MuJoCo's own
``actuator_force`` and ``ten_length``, and the chain built by ``to_mjcf``."""

from __future__ import annotations

import inspect
import math
import re

import mujoco
import numpy as np
import pytest

import tdcr
from tdcr.mujoco import MujocoChain, MujocoModelMap, from_model, prediction

pytestmark = pytest.mark.mujoco


def _robot(convention: str = "torsion_free") -> tdcr.Robot:
    # angles outside [0, 2π) and unsorted: from_model reads them as atan2 mod 2π
    return tdcr.Robot(
        [
            tdcr.Segment(0.12, 0.01, tendon_angles=[-0.5, 1.6, 3.7], disks=6),
            tdcr.Segment(0.08, 0.008, tendon_angles=[7.0, 2.0, 4.1], disks=5),
        ],
        convention=convention,
    )


def test_the_chain_is_a_map_of_its_own_model():
    robot = _robot("paper")
    chain = MujocoChain(robot)
    mp = chain.model_map
    assert isinstance(mp, MujocoModelMap)
    assert mp.tendon_ids == tuple(range(robot.n_tendons)) and mp.actuator_signs == (1.0,) * robot.n_tendons
    assert [s.disks for s in mp.robot.segments] == list(chain.disks_per_segment)
    assert mp.bending_stiffness == chain.bending_stiffness
    read = from_model(chain.model).robot  # the rounding of the written sites only
    for x, y in zip(read.segments, robot.segments):
        assert x.length == pytest.approx(y.length, abs=1e-15)
        assert x.tendon_radius == pytest.approx(y.tendon_radius, abs=1e-15)
        for u, v in zip(x.tendon_angles, y.tendon_angles):
            assert abs(math.remainder(u - v, 2 * math.pi)) < 1e-12


@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
def test_chain_and_an_independent_map_of_its_model_agree_on_one_state(convention):
    robot = _robot(convention)
    chain = MujocoChain(robot, gravity=True, disk_mass=0.002)
    u = [2.0, 0.0, 0.5, 0.0, 1.0, 0.3]
    rep = chain.compare(tensions=u)
    assert rep.converged, rep.reason
    mp = from_model(chain.model)
    other = mp.compare(chain.data, equilibrium=rep.equilibrium)
    np.testing.assert_allclose(other.tensions, u, atol=1e-9)
    np.testing.assert_allclose(rep.tensions, u, atol=1e-9)
    np.testing.assert_allclose(other.disk_frames, rep.disk_frames, atol=1e-12)
    np.testing.assert_allclose(other.segment_tendon_lengths, rep.segment_tendon_lengths, atol=1e-12)
    q_phys = lambda q, c: np.asarray(tdcr._core._to_torsion_free(np.asarray(q, float), c))  # noqa: E731
    np.testing.assert_allclose(q_phys(other.q_disk, "torsion_free"), q_phys(rep.q_disk, convention), atol=1e-9)
    assert other.prediction == rep.prediction and rep.prediction.startswith("disk-chain statics")
    np.testing.assert_allclose(
        q_phys(other.q_predicted, "torsion_free"), q_phys(rep.q_predicted, convention), atol=1e-7
    )
    # and the chain's qpos is the map's
    q = [4.0, 0.7, 6.0, -2.0]
    np.testing.assert_allclose(chain.qpos_from_q(q), mp.qpos_from_q(q_phys(q, convention)), atol=1e-14)


def test_hinge_triple_qpos_is_the_exact_disk_law_for_an_imported_model():
    robot = _robot()
    chain = MujocoChain(robot, torsion_stiffness=0.005)
    mp = from_model(chain.model)
    q = np.array([9.0, 0.8, -12.0, 2.5])  # strong bends: first order would be far off
    data = mujoco.MjData(chain.model)
    data.qpos[:] = mp.qpos_from_q(q)
    mujoco.mj_kinematics(chain.model, data)
    want = tdcr.Robot(list(mp.robot.segments)).disk_frames(q)
    np.testing.assert_allclose(mp.disk_frames(data), want, atol=1e-12)
    np.testing.assert_allclose(chain.qpos_from_q(q), mp.qpos_from_q(q), atol=1e-14)


def _servo_model(gear: int) -> tuple:
    """tdcr's length-servo chain, with the servos' gear flipped when ``gear`` is −1 (ctrl is
    then −target and a pull is a positive actuator force)."""
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    xml = tdcr.mjcf.to_mjcf(robot, actuation="length", max_tension=20.0)
    if gear == -1:
        xml = re.sub(r'forcerange="[^"]*"', 'gear="-1" forcerange="0 20"', xml)
    return robot, mujoco.MjModel.from_xml_string(xml)


@pytest.mark.parametrize("gear", [1, -1])
def test_an_overstretched_servo_is_pulled_whatever_its_gear(gear):
    robot, model = _servo_model(gear)
    mp = from_model(model)
    target = robot.tendon_lengths([3.0, 0.4], reference="base")
    data = mujoco.MjData(model)
    short = mp.solve(lengths=target - [0.003, 0.003, 0.0], data=data)  # two shorter: cannot follow
    assert not short.converged and "infeasible" in short.reason
    assert "pulled with 20 N" in short.reason and "slack" not in short.reason, short.reason
    np.testing.assert_allclose(mp.tensions(data), -gear * np.asarray(data.actuator_force), atol=1e-12)
    assert np.all(mp.tensions(data) > 19.0)
    long = mp.solve(lengths=target + 0.005)  # all three longer: slack
    assert not long.converged and "slack" in long.reason, long.reason


def test_a_tension_beyond_the_motor_ctrlrange_is_refused_not_clamped():
    chain = MujocoChain(tdcr.Robot.uniform(1, 0.2, 0.01, disks=8), max_tension=5.0)
    mp = from_model(chain.model)
    with pytest.raises(ValueError, match=r"tensions: tdcr tendon 1 .*0…5 N .*ctrlrange"):
        mp.solve([1.0, 6.0, 0.0])
    with pytest.raises(ValueError, match=r"tensions: expected finite pulls in \[0, 5\] N"):
        chain.solve(tensions=[1.0, 6.0, 0.0])
    assert mp.solve([1.0, 5.0, 0.0]).converged


def test_a_zero_stiffness_hinge_chain_falls_back_on_its_stiffness():
    chain = MujocoChain(tdcr.Robot.uniform(1, 0.2, 0.01, disks=10), bending_stiffness=0.0, torsion_stiffness=0.01)
    for pred in (chain.predict([1.0, 0.0, 0.0]), from_model(chain.model).predict([1.0, 0.0, 0.0])):
        assert pred.text.startswith("κ = M/EI (fallback: bending stiffness"), pred.text
        np.testing.assert_array_equal(pred.q[0::2], 0.0)  # EI = 0 is predicted straight


def test_prediction_reads_only_the_maps_public_interface():
    assert not re.search(r"\bmp\._", inspect.getsource(prediction))


def _tdcr_xml_with(extra: str) -> str:
    """tdcr's one-segment chain with ``extra`` bodies on its third disk."""
    xml = MujocoChain(tdcr.Robot.uniform(1, 0.2, 0.01, disks=6)).xml
    anchor = '<body name="disk_1_4"'
    assert anchor in xml
    return xml.replace(anchor, extra + anchor, 1)


def test_a_jointed_branch_deep_below_the_backbone_is_refused_and_a_rigid_one_read():
    deep = (
        '<body name="arm" pos="0.05 0 0"><geom size="0.01"/><body name="hand" pos="0.01 0 0">'
        '<joint type="hinge"/><inertial pos="0 0 0" mass="0.001" diaginertia="1e-7 1e-7 1e-7"/>'
        "</body></body>"
    )
    with pytest.raises(ValueError, match=r"branching chains: body \d+ \('disk_1_3'\) has a second child.*'arm'"):
        from_model(mujoco.MjModel.from_xml_string(_tdcr_xml_with(deep)))
    rigid = '<body name="camera" pos="0.05 0 0"><geom size="0.01"/><body name="lens"><geom size="0.005"/></body></body>'
    rigid = rigid.replace("<geom", '<inertial pos="0 0 0" mass="0.001" diaginertia="1e-7 1e-7 1e-7"/><geom')
    mp = from_model(mujoco.MjModel.from_xml_string(_tdcr_xml_with(rigid)))
    assert [s.disks for s in mp.robot.segments] == [6]
