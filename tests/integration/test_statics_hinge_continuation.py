"""Hinge-jointed statics (universal joints: a hinge pair about x then y per joint) continues in
the load where Newton from κ = M/EI and from the straight chain fail, as the ball-joint solver
does, and reports the same path fields.

Checked against MuJoCo independently of tdcr's solvers (``tests/_mujoco_rest.py``): a heavily
damped simulation of ``to_mjcf``'s chain with its ball joints replaced by hinge pairs, the load
ramped up and held until it comes to rest, polished by Newton's method on MuJoCo's forces."""

from __future__ import annotations

import numpy as np

import tdcr
from _mujoco_rest import damped_rest

ROBOT = tdcr.Robot.uniform(3, 0.1, 0.008, radius=0.012)
N = 8
JOINTS = tdcr.statics.hinge_joints(ROBOT, "universal", disks_per_segment=N, bending_stiffness=0.01)


def test_random_loads_on_hinge_pairs_equal_mujoco_rest():
    rng = np.random.default_rng(27)
    continued = compared = 0
    for case in range(12):
        t = rng.uniform(0.0, 2.0, 9) * (rng.uniform(size=9) < 0.5)
        d = rng.normal(size=3)
        force = d / np.linalg.norm(d) * rng.uniform(0.5, 3.0)
        gravity = [0.0, 0.0, -9.81] if case % 2 else [0.0, 0.0, 0.0]
        res = ROBOT.statics(t, disks_per_segment=N, tip_force=force, gravity=gravity, joints=JOINTS)
        rest = damped_rest(ROBOT, N, t, force=force, gravity=gravity, universal=True)
        if not rest.at_rest or np.max(rest.bends) >= 3.0:
            continue
        compared += 1
        assert rest.residual < 1e-12, rest
        assert res.converged, (case, res.reason)
        assert res.load_fraction == 1.0
        if res.continuation_steps > 0:
            continued += 1
            assert "continuation in the load" in res.reason, res.reason
            assert res.min_stiffness_eigenvalue > 0 and np.all(np.isfinite(res.tip_jacobian))
        err = np.max(np.linalg.norm(rest.disk_positions - res.disk_frames[:, :3, 3], axis=1))
        assert err <= 1e-6, (case, err)
    # the sample exercises the continuation (plain Newton fails there), and most cases compare
    assert compared >= 10 and continued >= 3, (compared, continued)


def test_hinge_column_past_its_buckling_load_says_where():
    # an upright column of hinge pairs under 1.5× its Euler load with no pull: the straight
    # chain is stable up to ~2/3 of the load and continuation has no stable branch past it
    robot = tdcr.Robot.uniform(1, 0.1, 0.008, radius=0.012)
    joints = tdcr.statics.hinge_joints(robot, "universal", bending_stiffness=0.01)
    pcr = np.pi**2 * 0.01 / (4 * 0.1**2)
    res = robot.statics([0.0, 0.0, 0.0], tip_force=[0.0, 0.0, -1.5 * pcr], joints=joints)
    assert not res.converged
    assert res.reason.startswith("no stable equilibrium") and "unstable" in res.reason, res.reason
    assert 0.6 < res.load_fraction < 0.75, res.load_fraction
    assert f"load fraction {res.load_fraction:.4f}" in res.reason
    # the ball chain of the same stiffness stops at the same load fraction (in-plane buckling)
    ball = robot.statics([0.0, 0.0, 0.0], tip_force=[0.0, 0.0, -1.5 * pcr])
    assert abs(ball.load_fraction - res.load_fraction) < 1e-3
