"""tdcr against MuJoCo (the ``tdcr[mujoco]`` extra), run for real.

mujoco (>=4,<5) is imported directly, not skipped: the test extra installs it. Tests that make
MuJoCo raise warnings run in a temporary directory, since MuJoCo appends them to
``MUJOCO_LOG.TXT`` in the working directory.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

import tdcr
from tdcr import mjcf
from tdcr.mujoco import (
    ComparisonReport,
    MujocoChain,
    compare,
    import_mujoco,
    plot_comparison,
    solve_equilibrium,
)

# 1e-6 mm
POS_TOL = 1e-9


def random_q(rng: np.random.Generator, m: int, kmax: float = 8.0) -> np.ndarray:
    return np.column_stack([rng.uniform(0.0, kmax, m), rng.uniform(-math.pi, math.pi, m)]).ravel()


def random_robot(rng: np.random.Generator, m: int, disks=(4, 13), **kw) -> tdcr.Robot:
    """Segments of different lengths, radii and disk counts."""
    segs = [
        tdcr.Segment(float(rng.uniform(0.1, 0.25)), float(rng.uniform(0.006, 0.012)), disks=int(rng.integers(*disks)))
        for _ in range(m)
    ]
    return tdcr.Robot(segs, **kw)


# ---------------------------------------------------------------------------------------------
# MJCF
# ---------------------------------------------------------------------------------------------


def test_mjcf_does_not_import_mujoco():
    code = (
        "import sys; sys.modules['mujoco'] = None\n"  # any import of mujoco now fails
        "import tdcr, tdcr.mjcf, tdcr.mujoco\n"
        "r = tdcr.Robot.uniform(2, 0.2, 0.01)\n"
        "xml = tdcr.mjcf.to_mjcf(r)\n"
        "assert xml.startswith('<mujoco') and 'tendon_2_3' in xml\n"
        "try:\n"
        "    tdcr.mujoco.compare(r, q=[0, 0, 0, 0])\n"
        "except ImportError as e:\n"
        "    assert \"pip install 'tdcr[mujoco]'\" in str(e), e\n"
        "else:\n"
        "    raise SystemExit('no ImportError')\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_import_error_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ImportError, match=r"pip install 'tdcr\[mujoco\]'"):
        import_mujoco()


@pytest.mark.parametrize("m", [1, 2, 3, 4])
@pytest.mark.parametrize("actuation", ["tension", "length"])
@pytest.mark.parametrize("gravity", [False, True])
def test_xml_compiles_with_documented_structure(m, actuation, gravity):
    rng = np.random.default_rng(10 * m)
    robot = random_robot(rng, m)
    ei = [0.01 * (i + 1) for i in range(m)]
    xml = mjcf.to_mjcf(robot, bending_stiffness=ei, actuation=actuation, gravity=gravity)
    model = mujoco.MjModel.from_xml_string(xml)
    counts = [s.disks for s in robot.segments]
    n = sum(counts)
    assert model.nbody == 2 + n  # world, base disk, disks
    assert model.njnt == n and np.all(model.jnt_type == mujoco.mjtJoint.mjJNT_BALL)
    assert model.ntendon == robot.n_tendons == model.nu
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    assert np.allclose(model.opt.gravity, [0, 0, -9.81] if gravity else [0, 0, 0])
    name = lambda obj, i: mujoco.mj_id2name(model, obj, i)  # noqa: E731
    assert name(mujoco.mjtObj.mjOBJ_BODY, 1) == mjcf.disk_name(0, 0)
    k = 0
    for i, seg in enumerate(robot.segments):
        ds = seg.length / seg.disks
        for d in range(1, seg.disks + 1):
            assert name(mujoco.mjtObj.mjOBJ_BODY, 2 + k) == mjcf.disk_name(i + 1, d)
            assert name(mujoco.mjtObj.mjOBJ_JOINT, k) == mjcf.joint_name(i + 1, d)
            assert model.jnt_stiffness[k] == pytest.approx(ei[i] / ds, rel=1e-15)
            assert np.allclose(model.jnt_pos[k], [0, 0, -ds / 2])
            assert np.allclose(model.body_pos[2 + k], [0, 0, ds])
            k += 1
    t = 0
    for i, seg in enumerate(robot.segments):
        for j, beta in enumerate(seg.tendon_angles):
            assert name(mujoco.mjtObj.mjOBJ_TENDON, t) == mjcf.tendon_name(i + 1, j + 1)
            assert name(mujoco.mjtObj.mjOBJ_ACTUATOR, t) == mjcf.actuator_name(i + 1, j + 1)
            assert model.actuator_trnid[t, 0] == t
            # holes on the base disk and every disk of segments 1..i
            assert model.tendon_num[t] == 1 + sum(counts[: i + 1])
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, mjcf.site_name(i + 1, j + 1, i + 1, seg.disks))
            r = seg.tendon_radius
            assert np.allclose(model.site_pos[sid], [r * math.cos(beta), r * math.sin(beta), 0])
            if actuation == "tension":
                assert model.actuator_gear[t, 0] == -1.0
                assert model.actuator_ctrlrange[t, 0] == 0.0
            else:
                assert model.actuator_forcelimited[t]
                assert model.actuator_forcerange[t, 1] <= 0.0  # pull-only
            t += 1


def test_to_mjcf_method_and_validation():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01)
    assert robot.to_mjcf() == mjcf.to_mjcf(robot)  # no disks declared: 10 per segment
    assert mjcf.disk_counts(tdcr.Robot.uniform(2, 0.2, 0.01, disks=7)) == [7, 7]
    with pytest.raises(ValueError, match="actuation"):
        mjcf.to_mjcf(robot, actuation="torque")
    with pytest.raises(ValueError, match="bending_stiffness"):
        mjcf.to_mjcf(robot, bending_stiffness=-1.0)
    with pytest.raises(ValueError, match="disks_per_segment"):
        mjcf.to_mjcf(robot, disks_per_segment=0)
    with pytest.raises(ValueError, match="disk_radius"):
        mjcf.to_mjcf(robot, disk_radius=0.005)  # smaller than the holes


# ---------------------------------------------------------------------------------------------
# The discrete chain: tdcr.disk_frames against MuJoCo
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_disk_frames_match_mujoco_kinematically(m):
    rng = np.random.default_rng(100 + m)
    robot = random_robot(rng, m)
    chain = MujocoChain(robot)
    for _ in range(5):
        q = random_q(rng, m)
        rep = chain.compare(q=q)
        ref = robot.disk_frames(q)
        assert rep.disk_frames.shape == ref.shape
        assert np.max(np.linalg.norm(rep.disk_frames[:, :3, 3] - ref[:, :3, 3], axis=1)) <= POS_TOL
        assert np.max(np.abs(rep.disk_frames[:, :3, :3] - ref[:, :3, :3])) <= 1e-12
        assert rep.refit_chain_position_error <= POS_TOL and rep.refit_chain_rotation_error <= 1e-12
        # MuJoCo's spatial tendons obey tdcr's disk chord law (E7)
        assert np.allclose(rep.tendon_lengths, robot.tendon_lengths(q, reference="base"), rtol=0, atol=1e-13)
        assert np.allclose(rep.segment_tendon_lengths, robot.tendon_lengths(q, "segment"), rtol=0, atol=1e-13)
        # the chord-corrected law recovers q; the continuous law returns 2·tan(δ/2)/ds
        assert np.allclose(rep.q_disk[0::2], q[0::2], rtol=1e-9, atol=1e-9)
        for i, seg in enumerate(robot.segments):
            ds = seg.length / seg.disks
            assert rep.q_continuous[2 * i] == pytest.approx(2 * math.tan(q[2 * i] * ds / 2) / ds, rel=1e-9)
        assert np.all(rep.circle_fit_residual <= 1e-12)


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_length_equilibrium_matches_disk_frames(m):
    rng = np.random.default_rng(200 + m)
    # coarse disks under the servos' internal tension buckle in a zig-zag the servos cannot
    # see (a real instability, reported as such): keep ΣT·ds²/(4·EI) below 1 here
    robot = random_robot(rng, m, disks=(8, 16))
    chain = MujocoChain(robot, actuation="length")
    for _ in range(3):
        q = random_q(rng, m, kmax=5.0)
        target = robot.tendon_lengths(q, reference="base")
        rep = chain.compare(lengths=target)
        assert rep.converged, rep.reason
        assert rep.mode == "lengths" and rep.refit_law == "disk"
        # the equilibrium is an exact disk chain, and tdcr's FK reproduces it
        ref = robot.disk_frames(rep.q_disk)
        assert np.max(np.linalg.norm(rep.disk_frames[:, :3, 3] - ref[:, :3, 3], axis=1)) <= POS_TOL
        assert rep.refit_chain_position_error <= POS_TOL
        # tdcr's own length → configuration map agrees with the report's recovery
        q_tdcr = robot.configuration(rep.tendon_lengths, reference="base")
        assert np.allclose(q_tdcr[0::2], rep.q_disk[0::2], atol=1e-8)
        # a pull-only servo settles |force|/kp past its target: near q, tendons taut or slack
        assert np.all(rep.tensions >= -1e-12)
        assert np.max(np.abs(rep.tendon_lengths - target)) <= 1e-4
        assert np.allclose(rep.q_disk[0::2], q[0::2], atol=0.05)


@pytest.mark.parametrize("m", [1, 2, 3, 4])
def test_tension_equilibrium_is_a_disk_chain(m):
    rng = np.random.default_rng(300 + m)
    robot = random_robot(rng, m)
    chain = MujocoChain(robot, bending_stiffness=0.02)
    for _ in range(3):
        tensions = rng.uniform(0.0, 2.0, robot.n_tendons)
        rep = chain.compare(tensions=tensions)
        assert rep.converged, rep.reason
        eq = rep.equilibrium
        assert eq.residual <= eq.tolerance and eq.min_stiffness > 0 and eq.warnings == ()
        assert np.allclose(rep.tensions, tensions)
        ref = robot.disk_frames(rep.q_disk)
        assert np.max(np.linalg.norm(rep.disk_frames[:, :3, 3] - ref[:, :3, 3], axis=1)) <= POS_TOL
        assert np.all(rep.circle_fit_residual <= 1e-10)
        # an independent check of the equilibrium with a fresh MjData
        data = mujoco.MjData(chain.model)
        data.qpos[:] = eq.qpos
        data.ctrl[:] = tensions
        mujoco.mj_forward(chain.model, data)
        f = data.qfrc_actuator + data.qfrc_passive - data.qfrc_bias
        assert np.max(np.abs(f)) <= 1e-10
        # the prediction is the disk-chain statics: the same chain, so the same (κ, φ)
        assert rep.prediction.startswith("disk-chain statics"), rep.prediction
        assert rep.predicted_tip_position_error <= 1e-9
        np.testing.assert_allclose(rep.q_predicted[0::2], rep.q_disk[0::2], rtol=1e-7, atol=1e-9)


def test_equilibrium_from_far_start_and_simulation():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01, disks=8)
    chain = MujocoChain(robot)
    chain.data.ctrl[:] = [1.5, 0, 0, 0, 0.5, 0]
    newton = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([0, 0, 0, 0]))
    sim = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([1, 2, 3, -1]), method="simulate")
    assert newton.converged and sim.converged, (newton.reason, sim.reason)
    assert sim.method == "simulation+newton" and sim.simulation_steps > 0
    assert np.allclose(newton.qpos, sim.qpos, atol=1e-9)


def test_gravity_bends_the_chain_off_constant_curvature():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01, disks=10)
    rep = compare(robot, tensions=[1, 0, 0, 0, 1, 0], gravity=True, mjcf_options={"disk_mass": 2e-4})
    assert rep.converged, rep.reason
    assert rep.equilibrium.residual <= rep.equilibrium.tolerance
    assert np.all(rep.circle_fit_residual > 1e-6)  # no longer circular arcs


# ---------------------------------------------------------------------------------------------
# Continuous constant curvature against the chain
# ---------------------------------------------------------------------------------------------


def slope(ns, errors):
    return float(np.polyfit(np.log(ns), np.log(errors), 1)[0])


def test_continuous_error_falls_as_inverse_square_of_disks():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01)
    q = [4.0, 0.3, 3.0, -1.2]
    ns = [4, 8, 16, 32, 64]
    reps = [compare(robot, q=q, disks_per_segment=n) for n in ns]
    tip = [r.refit_tip_position_error for r in reps]
    arc = [r.refit_max_disk_position_error for r in reps]
    assert slope(ns, tip) == pytest.approx(-2.0, abs=0.05)
    assert slope(ns, arc) == pytest.approx(-2.0, abs=0.05)
    assert all(r.refit_tip_rotation_error < 1e-12 for r in reps)  # end disks have CC orientation
    assert all(r.refit_chain_position_error < POS_TOL for r in reps)


def test_continuous_law_error_falls_as_inverse_square_under_tension():
    robot = tdcr.Robot.uniform(2, 0.2, 0.01)  # no disks: tdcr uses the continuous law
    ns = [4, 8, 16, 32, 64]
    reps = [compare(robot, tensions=[2, 0, 0, 0, 1, 0], disks_per_segment=n) for n in ns]
    assert all(r.converged and r.refit_law == "continuous" for r in reps)
    assert slope(ns, [r.refit_tip_position_error for r in reps]) == pytest.approx(-2.0, abs=0.2)
    kappa_gap = [abs(r.q_continuous[0] - r.q_disk[0]) for r in reps]
    assert slope(ns, kappa_gap) == pytest.approx(-2.0, abs=0.25)


# ---------------------------------------------------------------------------------------------
# Conventions (ERRATA E17)
# ---------------------------------------------------------------------------------------------


def test_paper_convention_rolls_the_tip_by_phi():
    rng = np.random.default_rng(5)
    paper = tdcr.Robot.uniform(1, 0.2, 0.01, convention="paper", disks=10)
    tf = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    for _ in range(10):
        q = [float(rng.uniform(0.5, 8)), float(rng.uniform(-math.pi, math.pi))]
        rp, rt = compare(paper, q=q), compare(tf, q=q)
        assert rp.refit_tip_rotation_error == pytest.approx(abs(q[1]), abs=1e-9)
        assert rt.refit_tip_rotation_error <= 1e-12
        assert rp.refit_tip_position_error == pytest.approx(rt.refit_tip_position_error, abs=1e-15)
        assert np.allclose(rp.disk_frames, rt.disk_frames, atol=1e-15)
    # under tension the recovered paper q rolls the tip by φ as well
    rep = compare(paper, tensions=[0, 2, 0])
    assert rep.converged
    assert rep.refit_tip_rotation_error == pytest.approx(abs(rep.q_disk[1]), abs=1e-9)


def test_paper_convention_chain_uses_cumulative_phi():
    paper = tdcr.Robot.uniform(3, 0.2, 0.01, convention="paper", disks=10)
    q = np.array([3.0, 2.0, 2.0, 1.0, 1.0, 1.5])
    rep = compare(paper, q=q)
    psi = float((q[1::2].sum() + math.pi) % (2 * math.pi) - math.pi)
    assert rep.refit_tip_rotation_error == pytest.approx(abs(psi), abs=1e-9)
    assert rep.refit_chain_position_error <= POS_TOL
    assert np.allclose(rep.q_disk, q, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# Failures are reported, never returned as converged
# ---------------------------------------------------------------------------------------------


def test_buckling_actuation_is_not_converged():
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    # ΣT·ds/4 > EI/ds: the straight chain is an unstable equilibrium (f = 0 there)
    for tensions in ([300, 300, 300], [300, 301, 300]):
        rep = compare(robot, tensions=tensions)
        assert not rep.converged
        assert "unstable" in rep.reason
        assert rep.equilibrium.min_stiffness < 0


def test_mujoco_reset_is_not_reported_as_rest(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT here
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    # an explicit integrator at 50 ms without damping diverges; MuJoCo then resets mjData
    chain = MujocoChain(robot, timestep=0.05, integrator="Euler", damping=0.0)
    chain.data.ctrl[:] = [5, 0, 0]
    for _ in range(2):  # a second reset on the same mjData is caught as well
        res = solve_equilibrium(
            chain.model, chain.data, chain.qpos_from_q([2.0, 0.5]), method="simulate", tune_simulation=False
        )
        assert not res.converged
        assert "mjWARN_BADQACC" in res.warnings
        assert "reset" in res.reason
        # what a naive test would have seen: the straight pose at rest
        assert np.allclose(res.qpos, chain.model.qpos0) and np.all(chain.data.qvel == 0)


def test_infeasible_length_targets_are_not_converged(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    q = [3.0, 0.4]
    target = robot.tendon_lengths(q, reference="base")
    for offset in (+0.005, -0.005):  # too long (slack) / too short (overstretched, buckles)
        rep = compare(robot, lengths=target + offset)
        assert not rep.converged
        assert "infeasible" in rep.reason


def test_zero_stiffness_is_not_converged():
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    rep = compare(robot, tensions=[1, 0, 0], bending_stiffness=0.0)
    assert not rep.converged and "stiffness" in rep.reason
    assert rep.equilibrium.method == "none"


def test_iteration_and_step_limits_are_kept():
    """max_iter and max_steps bound the work done (counted, not timed)."""
    robot = tdcr.Robot.uniform(2, 0.2, 0.01, disks=10)
    chain = MujocoChain(robot)
    chain.data.ctrl[:] = [2, 0, 0, 0, 2, 0]
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([0, 0, 0, 0]), method="newton", max_iter=1)
    assert not res.converged and "did not converge" in res.reason
    assert res.iterations == 1 and res.simulation_steps == 0
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([0, 0, 0, 0]), method="simulate", max_steps=10)
    assert not res.converged and "rest" in res.reason
    assert res.simulation_steps == 10 and res.iterations == 0


def test_input_validation():
    robot = tdcr.Robot.uniform(1, 0.2, 0.01, disks=10)
    with pytest.raises(ValueError, match="exactly one"):
        compare(robot)
    with pytest.raises(ValueError, match="exactly one"):
        compare(robot, tensions=[1, 0, 0], q=[0, 0])
    with pytest.raises(ValueError, match="tensions"):
        compare(robot, tensions=[-1, 0, 0])
    with pytest.raises(ValueError, match="tensions"):
        compare(robot, tensions=[1, 0])
    with pytest.raises(ValueError, match="q"):
        compare(robot, q=[0, 0, 0])
    chain = MujocoChain(robot)
    with pytest.raises(ValueError, match="actuation='length'"):
        chain.compare(lengths=[0.2, 0.2, 0.2])


# ---------------------------------------------------------------------------------------------
# Report, plot, speed
# ---------------------------------------------------------------------------------------------


def test_report_is_frozen():
    rep = compare(tdcr.Robot.uniform(1, 0.2, 0.01, disks=10), tensions=[1, 0, 0])
    assert isinstance(rep, ComparisonReport)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rep.converged = False  # type: ignore[misc]
    with pytest.raises(ValueError):
        rep.disk_frames[0, 0, 0] = 1.0
    assert rep.disk_frames.shape == (11, 4, 4) and rep.tendon_lengths.shape == (3,)
    assert rep.circle_fit_residual.shape == (1,) and rep.solve_time > 0


def test_plot_comparison_headless():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    rep = compare(tdcr.Robot.uniform(2, 0.2, 0.01, disks=10), tensions=[1, 0, 0, 0, 0, 2])
    art = plot_comparison(rep)
    assert {"tdcr", "mujoco", "disks", "tip", "ax"} <= set(art)
    assert len(art["mujoco"].get_data_3d()[0]) == 21
    fig, ax = plt.subplots()
    art2 = plot_comparison(rep, ax=ax)
    assert art2["ax"] is ax and len(ax.lines) >= 3
    plt.close(fig)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_small_cases_converge_by_newton_in_a_few_evaluations(m):
    """Small cases converge by Newton's method from the tdcr prediction, without the damped
    simulation and in a handful of force evaluations: the work that keeps them fast (their
    time is measured in benchmarks/mujoco_solve.py)."""
    robot = tdcr.Robot.uniform(m, 0.2, 0.01, disks=10)
    rng = np.random.default_rng(m)
    rep = compare(robot, tensions=rng.uniform(0, 2, robot.n_tendons))
    eq = rep.equilibrium
    assert rep.converged, rep.reason
    assert eq.method == "newton" and eq.simulation_steps == 0
    assert eq.iterations <= 5 and eq.forward_calls <= 40, (eq.iterations, eq.forward_calls)


def test_six_segments_warm_started_solves_stay_cheap():
    """Warm-started solves of a 6-segment chain under slowly changing tensions converge by
    Newton without the simulation, in a few evaluations (timed in benchmarks/mujoco_solve.py,
    target 20 ms)."""
    robot = tdcr.Robot.uniform(6, 0.2, 0.01, disks=10)
    chain = MujocoChain(robot)
    rng = np.random.default_rng(6)
    tensions = rng.uniform(0, 2, robot.n_tendons)
    chain.solve(tensions=tensions)
    for _ in range(10):
        tensions = np.clip(tensions + 0.05 * rng.standard_normal(tensions.shape), 0, None)
        res, _ = chain.solve(tensions=tensions)
        assert res.converged, res.reason
        assert res.method == "newton" and res.simulation_steps == 0
        assert res.iterations <= 5 and res.forward_calls <= 40, (res.iterations, res.forward_calls)
