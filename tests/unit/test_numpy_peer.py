"""The benchmarks' peers model the same robot as tdcr: agreement checks, no timing.

``benchmarks/numpy_pcc.py`` (the numpy peer) must agree with the core to 1e-12 (absolute, SI
units) for every configuration, including the special bends of ERRATA E3 and both sides of the
series cut-offs of either implementation; its batch path must equal its per-call path. The
optional peers of ``benchmarks/peers.py`` (JAX, the exact Pinocchio PCC chain, the rigid
MuJoCo/Pinocchio chains) are checked when installed.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import tdcr

from _kin_util import LENGTHS, RADII, random_configurations

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
sys.path.insert(0, str(BENCH))
import numpy_pcc  # noqa: E402
import peers  # noqa: E402

TOL = 1e-12
# numpy_pcc switches (t − sin t)/t³ to its series at |t| = 0.25
CUTOFF_THETAS = [0.25 - 1e-9, 0.25, 0.25 + 1e-9, -0.25, 0.1, 3.0, 6.0]


def robots(convention):
    segs = [tdcr.Segment(ell, r) for ell, r in zip(LENGTHS, RADII)]
    robot = tdcr.Robot(segs, convention=convention)
    return robot, numpy_pcc.NumpyPCC.from_robot(robot)


def configurations(seed=0, n=60):
    rng = np.random.default_rng(seed)
    qs = random_configurations(rng, LENGTHS, n)
    extra = np.array(
        [[t / ell if k % 2 == 0 else 0.7 for k, ell in enumerate(np.repeat(LENGTHS, 2))] for t in CUTOFF_THETAS]
    )
    return np.concatenate([qs, extra])


def max_abs(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
def test_forward_and_jacobians_match_core(convention):
    robot, peer = robots(convention)
    for q in configurations():
        assert max_abs(peer.forward(q), robot.forward(q)) <= TOL, q
        for kind in ("hybrid", "spatial", "body"):
            assert max_abs(peer.jacobian(q, kind), robot.jacobian(q, kind=kind)) <= TOL, (kind, q)


@pytest.mark.parametrize("reference", ["segment", "base"])
def test_tendon_lengths_match_core(reference):
    robot, peer = robots("torsion_free")
    for q in configurations(seed=1):
        assert max_abs(peer.tendon_lengths(q, reference), robot.tendon_lengths(q, reference=reference)) <= TOL, q


@pytest.mark.parametrize("m", [1, 6, 24])
def test_benchmark_robot_matches_core(m):
    robot = tdcr.Robot.uniform(m, length=0.2, tendon_radius=0.015, radius=0.02)
    peer = numpy_pcc.NumpyPCC.from_robot(robot)
    q = np.array([1.5 + 0.1 * i if i % 2 == 0 else 0.3 * i for i in range(2 * m)])
    assert max_abs(peer.forward(q), robot.forward(q)) <= TOL
    assert max_abs(peer.jacobian(q), robot.jacobian(q)) <= TOL
    assert max_abs(peer.jacobian(q, "spatial"), robot.jacobian(q, kind="spatial")) <= TOL
    assert max_abs(peer.tendon_lengths(q, "base"), robot.tendon_lengths(q, reference="base")) <= TOL


@pytest.mark.parametrize("convention", ["torsion_free", "paper"])
def test_batch_equals_per_call_and_core(convention):
    robot, peer = robots(convention)
    qs = configurations(seed=2, n=40)
    for kind in ("hybrid", "spatial", "body"):
        batch = peer.jacobian(qs, kind)
        assert batch.shape == (qs.shape[0], 6, qs.shape[1])
        assert max_abs(batch, [peer.jacobian(q, kind) for q in qs]) <= 1e-15
        assert max_abs(batch, robot.jacobian(qs, kind=kind)) <= TOL
    assert max_abs(peer.forward(qs), robot.forward(qs)) <= TOL
    assert max_abs(peer.tendon_lengths(qs, "base"), [peer.tendon_lengths(q, "base") for q in qs]) <= 1e-15


def test_dcm_position_is_pinv_of_position_jacobian():
    robot, peer = robots("torsion_free")
    q = configurations(seed=3, n=1)[0]
    v = np.array([0.01, -0.02, 0.005])
    expected = np.linalg.pinv(robot.jacobian(q)[:3]) @ v
    assert max_abs(peer.dcm_position(q, v), expected) <= 1e-10


def test_unknown_options_raise():
    _, peer = robots("torsion_free")
    q = np.zeros(2 * len(LENGTHS))
    with pytest.raises(ValueError):
        peer.jacobian(q, "bogus")
    with pytest.raises(ValueError):
        peer.tendon_lengths(q, "bogus")
    with pytest.raises(ValueError):
        numpy_pcc.forward(LENGTHS, q, "bogus")


def test_jax_model_matches_numpy():
    pytest.importorskip("jax")
    m = 2
    robot = tdcr.Robot.uniform(m, length=0.2, tendon_radius=0.015)
    jp = peers.JaxPCC([0.2] * m)
    rng = np.random.default_rng(4)
    qs = random_configurations(rng, [0.2] * m, 20)
    for q in qs[:5]:
        assert max_abs(jp.forward(q), robot.forward(q)) <= TOL
        assert max_abs(jp.jacobian(q), robot.jacobian(q)) <= TOL
    assert max_abs(jp.jacobian_batch(jp.device_put(qs)), robot.jacobian(qs)) <= TOL


@pytest.mark.parametrize("links", [1, 3, 10])
def test_pinocchio_pcc_chain_is_exact(links):
    pytest.importorskip("pinocchio")
    m = 3
    robot = tdcr.Robot.uniform(m, length=0.2, tendon_radius=0.015)
    chain = peers.PinPCC([0.2] * m, links=links)
    assert chain.nv == (2 * links + 3) * m
    rng = np.random.default_rng(5)
    for q in random_configurations(rng, [0.2] * m, 25):
        assert max_abs(chain.jacobian(q), robot.jacobian(q)) <= 1e-12, q
        assert max_abs(chain.jacobian(q, chain.pin.WORLD), robot.jacobian(q, kind="spatial")) <= 1e-12, q
        assert max_abs(chain.forward(q).homogeneous, robot.forward(q)[-1]) <= 1e-12, q


def test_rigid_chains_agree():
    pytest.importorskip("pinocchio")
    pytest.importorskip("mujoco")
    lengths = [0.2, 0.15, 0.25]
    pin_chain, mj_chain = peers.PinRigid(lengths), peers.MujocoRigid(lengths)
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 6)
        assert max_abs(mj_chain.jacobian(q), pin_chain.jacobian(q)) <= 1e-12
        assert max_abs(mj_chain.forward(q), pin_chain.forward(q).translation) <= 1e-12
