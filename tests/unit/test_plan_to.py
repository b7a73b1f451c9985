"""tdcr.plan_to: goal-directed planning on generated scenes, its verdict against an
independent numpy re-check, the infeasible scenes' reasons, reproducibility and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import tdcr
from _plan_to_util import recheck
from tdcr.scenarios import goal_scenes, infeasible_goal_scenes

N_QUICK = 12  # the 100-scene run is tests/integration/test_plan_to_100.py (slow)


@pytest.fixture(scope="module")
def scenes():
    return goal_scenes(N_QUICK, 0)


@pytest.fixture(scope="module")
def plans(scenes):
    return [s.run(time_limit=2.0, seed=7) for s in scenes]


def test_feasible_scenes_succeed(scenes, plans):
    ok = sum(p.success for p in plans)
    assert ok >= 0.95 * len(plans), [p.reason for p in plans if not p.success]
    assert {s.goal_kind for s in scenes} == {"position", "pose", "config"}
    assert {s.blocking for s in scenes} == {"tip_line", "straight_motion"}


def test_verdict_agrees_with_numpy_recheck(scenes, plans):
    for s, p in zip(scenes, plans):
        problem = recheck(s, p)
        assert p.success == (problem == ""), (p.reason, problem)
        assert p.method == "rrt_connect" and p.seed == 7
        assert p.waypoints.shape[1] == s.robot.n_config and len(p.waypoints) >= 2
        assert p.state_checks > 0 and p.motion_checks > 0
        assert 0.0 < p.planning_time <= p.run_time


def test_straight_way_is_blocked(scenes):
    # the blocking obstacle really blocks: the straight C-space motion, or the straight
    # tip line, touches it (the same numpy clearance as the re-check)
    from _plan_to_util import sampled_clearance

    for s in scenes:
        qg = s.q_reference[-1]
        if s.blocking == "straight_motion":
            line = s.q0 + np.linspace(0.0, 1.0, 101)[:, None] * (qg - s.q0)
            assert sampled_clearance(s.robot, line, s.obstacles[:1]).min() < 0.0
        else:
            a = s.robot.forward(s.q0, coordinates="curvature")[-1, :3, 3]
            b = s.robot.forward(qg, coordinates="curvature")[-1, :3, 3]
            pts = a + np.linspace(0.0, 1.0, 201)[:, None] * (b - a)
            o = s.obstacles[0]
            assert (np.linalg.norm(pts - o.center, axis=1) - o.radius).min() < 0.0


def test_infeasible_scenes_give_the_reason():
    for s in infeasible_goal_scenes(0) + infeasible_goal_scenes(1):
        p = s.run(time_limit=1.0, seed=1)
        assert not p.success
        assert p.reason.startswith(s.expected_reason), (s.expected_reason, p.reason)
        assert p.q.shape == (1, s.robot.n_config)
    far = infeasible_goal_scenes(0)[1]
    assert "came within" in far.run(time_limit=1.0, seed=1).reason


def test_no_path_within_time_limit(scenes):
    s = next(s for s in scenes if s.goal_kind == "config")
    p = s.run(time_limit=0.0, seed=1)
    assert not p.success and p.reason.startswith("no path found within time_limit = 0"), p.reason


def test_fixed_seed_reproduces_the_plan(scenes):
    for s in scenes[:3]:
        a, b = s.run(time_limit=5.0, seed=11), s.run(time_limit=5.0, seed=11)
        for f in ("q", "t", "waypoints", "clearance", "tendon_lengths"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), f
        assert (a.reason, a.state_checks, a.motion_checks) == (b.reason, b.state_checks, b.motion_checks)
    c = scenes[0].run(time_limit=5.0)
    assert isinstance(c.seed, int)
    d = scenes[0].run(time_limit=5.0, seed=c.seed)
    assert np.array_equal(c.q, d.q)


def test_kappa_phi_coordinates_round_trip(scenes):
    s = next(s for s in scenes if s.goal_kind == "config")
    q0 = tdcr.to_kappa_phi(s.q0)
    p = tdcr.plan_to(s.robot, q0, tdcr.to_kappa_phi(s.goal), obstacles=s.obstacles, seed=3, time_limit=2.0)
    assert p.success, p.reason
    assert np.allclose(p.q[0], q0) and np.allclose(p.q_curvature()[-1], s.goal)


def test_many_queries_in_parallel_equal_the_single_calls(scenes):
    s = scenes[0]
    goals = [s.goal, s.robot.forward(s.q_reference[len(s.q_reference) // 2], coordinates="curvature")[-1][:3, 3]]
    q0s = np.stack([s.q0, s.q0])
    many = tdcr.plan_to_many(
        s.robot, q0s, goals, obstacles=s.obstacles, seed=5, time_limit=5.0, coordinates="curvature"
    )
    for i, p in enumerate(many):
        one = tdcr.plan_to(
            s.robot, s.q0, goals[i], obstacles=s.obstacles, seed=5 + i, time_limit=5.0, coordinates="curvature"
        )
        assert p.success and p.seed == 5 + i, p.reason
        assert np.array_equal(p.q, one.q) and p.reason == one.reason
    with pytest.raises(ValueError, match="goals"):
        tdcr.plan_to_many(s.robot, q0s, goals[:1], coordinates="curvature")
    with pytest.raises(ValueError, match="q0s"):
        tdcr.plan_to_many(s.robot, s.q0, goals, coordinates="curvature")
    with pytest.raises(TypeError):
        tdcr.plan_to_many(s.robot, q0s, goals, coordinates="curvature", tolerance=1.0)


def test_bad_input_is_refused_naming_the_argument(scenes):
    s = scenes[0]
    r, q0 = s.robot, s.q0
    cases = [
        (dict(goal=np.zeros(5)), ValueError, "goal"),
        (dict(goal=[np.nan, 0.0, 0.1]), ValueError, "goal"),
        (dict(goal=np.eye(4) * 2.0), ValueError, "goal"),
        (dict(q0=np.zeros(3)), ValueError, "q0"),
        (dict(time_limit=-1.0), ValueError, "time_limit"),
        (dict(time_limit=float("nan")), ValueError, "time_limit"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=1.5), TypeError, "seed"),
        (dict(goal_tolerance=0.0), ValueError, "goal_tolerance"),
        (dict(margin=-1e-3), ValueError, "margin"),
        (dict(dt=0.0), ValueError, "dt"),
        (dict(step=float("inf")), ValueError, "step"),
        (dict(max_curvature_rate=float("inf")), ValueError, "max_curvature_rate"),
        (dict(obstacles=[1]), TypeError, "obstacles"),
        (dict(coordinates="polar"), ValueError, "coordinates"),
    ]
    for kw, exc, name in cases:
        args = dict(goal=s.goal, q0=q0, coordinates="curvature")
        args.update(kw)
        goal, q = args.pop("goal"), args.pop("q0")
        with pytest.raises(exc, match=name):
            tdcr.plan_to(r, q, goal, **args)
    with pytest.raises(TypeError):
        tdcr.plan_to(r, q0, s.goal, coordinates="curvature", tolerance=1e-3)  # unknown option
    paper = tdcr.Robot.uniform(3, 0.1, 0.008, convention="paper")
    with pytest.raises(ValueError, match="goal: a tip pose"):  # the paper frame rolls the tip
        tdcr.plan_to(paper, np.zeros(6), np.eye(4))
    goal = np.array(s.goal)
    tdcr.plan_to(r, q0, goal, coordinates="curvature", time_limit=0.5, seed=1)
    assert np.array_equal(goal, s.goal)  # inputs are not mutated
