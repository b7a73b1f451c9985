"""tdcr.plan_to between and beyond the samples: stroke ranges proven along every edge (the
disk law is not linear in q), the certified clearance bound of the whole motion, the sample
spacing with a given dt, paper-convention robots, and the core's one options dict."""

from __future__ import annotations

import numpy as np
import pytest

import tdcr
from _plan_to_util import recheck, sampled_clearance
from tdcr import _core
from tdcr.planning import _obstacle_tuple
from tdcr.scenarios import goal_scenes

# One disk segment (5 gaps) whose tendon 1 (hole on −y) may lengthen by at most 4.2 mm: along
# κy = 10 1/m, κx from −10 to 10 1/m its change is 3.985 mm at both ends and 4.492 mm in the
# middle (the chord law's cos(δ/2) is largest where |κ| is least).
STROKE_HI = 0.0042
QA, QB = np.array([-10.0, 10.0]), np.array([10.0, 10.0])


def _disk_robot() -> tdcr.Robot:
    return tdcr.Robot([tdcr.Segment(0.1, 0.005, disks=5, radius=0.006, stroke=(-0.01, STROKE_HI))])


def _stroke_change(robot: tdcr.Robot, q: np.ndarray) -> np.ndarray:
    """Base-referenced tendon length changes from the straight robot (m), per row of q."""
    straight = robot.tendon_lengths(np.zeros(robot.n_config), coordinates="curvature")
    return np.array([robot.tendon_lengths(row, coordinates="curvature") - straight for row in q])


def test_an_edge_leaving_a_stroke_range_between_its_ends_is_not_certified():
    r = _disk_robot()
    lam = np.linspace(0.0, 1.0, 401)[:, None]
    change = _stroke_change(r, QA + lam * (QB - QA))
    assert change[0, 0] < STROKE_HI and change[-1, 0] < STROKE_HI and change[:, 0].max() > STROKE_HI + 2.5e-4
    far = [_obstacle_tuple(0, tdcr.Sphere([1.0, 1.0, 1.0], 0.01))]
    for obstacles in ([], far):
        checks = _core._GoalChecks(r, obstacles, 1e-3)
        assert checks.state(QA) and checks.state(QB) and not checks.state(0.5 * (QA + QB))
        assert not checks.motion(QA, QB)
        # an edge that stays within the range is certified
        assert checks.motion(np.array([-10.0, 12.0]), np.array([10.0, 12.0])) == bool(
            _stroke_change(r, np.array([-10.0, 12.0]) + lam * [20.0, 0.0])[:, 0].max() <= STROKE_HI
        )


def test_plan_goes_around_a_stroke_limit_and_stays_within_it_between_samples():
    r = _disk_robot()
    p = tdcr.plan_to(r, QA, QB, coordinates="curvature", seed=0)
    assert p.success, p.reason
    q = np.asarray(p.q)
    u = np.linspace(0.0, 1.0, 9)[:-1, None, None]
    fine = (q[:-1][None] + u * (q[1:] - q[:-1])[None]).reshape(-1, 2)
    change = _stroke_change(r, np.vstack([fine, q[-1:]]))
    assert change.max() <= STROKE_HI and change.min() >= -0.01


def test_stroke_certificate_against_dense_sampling():
    # every edge the certificate accepts keeps every stroke range at 200 points, and it
    # accepts edges that come close to a limit
    r = tdcr.Robot.uniform(2, 0.1, 0.005, disks=3, radius=0.006, stroke=(-0.004, 0.004))
    checks = _core._GoalChecks(r, [], 1e-3)
    rng = np.random.default_rng(3)
    lam = np.linspace(0.0, 1.0, 201)[:, None]
    accepted, closest = 0, np.inf
    while accepted < 40:
        qa, qb = rng.uniform(-12.0, 12.0, (2, 4))
        if not (checks.state(qa) and checks.state(qb)):
            continue
        change = _stroke_change(r, qa + lam * (qb - qa))
        within = bool(np.all(np.abs(change) <= 0.004))
        if checks.motion(qa, qb):
            assert within
            accepted += 1
            closest = min(closest, 0.004 - np.abs(change).max())
    assert closest < 3e-4


@pytest.fixture(scope="module")
def scenes_and_plans():
    scenes = goal_scenes(6, 1)
    return scenes, [s.run(time_limit=2.0, seed=3) for s in scenes]


def test_clearance_bound_is_certified_for_the_whole_motion(scenes_and_plans):
    for s, p in zip(*scenes_and_plans):
        assert p.success, p.reason
        assert recheck(s, p) == ""
        q = np.asarray(p.q)
        u = np.linspace(0.0, 1.0, 6)[:-1, None, None]
        fine = (q[:-1][None] + u * (q[1:] - q[:-1])[None]).reshape(-1, q.shape[1])
        dense = sampled_clearance(s.robot, fine, s.obstacles).min()
        assert 0.0 < p.clearance_bound <= min(p.worst_clearance, dense)
        assert p.worst_clearance == p.clearance.min()
        assert p.worst_clearance_time == p.t[np.argmin(p.clearance)]
        assert p.t[0] <= p.clearance_bound_time < p.t[-1]
        assert p.worst_tip_position_error == p.tip_position_error[-1]
        assert p.worst_tip_position_error_time == p.t[-1]


def test_clearance_bound_without_obstacles_is_infinite():
    r = tdcr.Robot.uniform(3, 0.1, 0.004, radius=0.005)
    p = tdcr.plan_to(r, np.zeros(6), np.array([3.0, 0.0, 0.0, 3.0, -2.0, 1.0]), coordinates="curvature", seed=0)
    assert p.success and p.clearance_bound == np.inf and np.isnan(p.clearance_bound_time)


def _largest_backbone_step(robot: tdcr.Robot, q: np.ndarray) -> float:
    pts = robot.backbone(q, 20, coordinates="curvature")
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=2).max())


def test_a_given_dt_keeps_the_sample_spacing(scenes_and_plans):
    s = scenes_and_plans[0][0]
    default = s.run(time_limit=2.0, seed=3)
    for dt in (0.02, 0.5):
        p = s.run(time_limit=2.0, seed=3, dt=dt)
        assert p.success, p.reason
        assert np.allclose(np.diff(p.t), dt)
        assert _largest_backbone_step(s.robot, np.asarray(p.q)) <= 2e-3
        # the same geometry: the path's waypoints are samples of both
        assert np.array_equal(p.q[-1], default.q[-1])
    p = s.run(time_limit=2.0, seed=3, dt=0.5, max_sample_step=5e-3)
    assert _largest_backbone_step(s.robot, np.asarray(p.q)) <= 5e-3


def test_straight_start_in_both_conventions():
    goal = np.array([0.03, 0.02, 0.27])
    obstacles = [tdcr.Sphere([0.0, 0.0, 0.33], 0.02)]
    plans = {}
    for conv in ("torsion_free", "paper"):
        r = tdcr.Robot.uniform(3, 0.1, 0.004, radius=0.005, convention=conv)
        p = tdcr.plan_to(r, np.zeros(6), goal, obstacles=obstacles, seed=2)
        assert p.success, (conv, p.reason)
        assert p.robot is r and p.coordinates == "kappa_phi"
        np.testing.assert_array_equal(p.q[0], np.zeros(6))
        tips = r.forward(np.asarray(p.q))[:, -1, :3, 3]
        assert np.linalg.norm(tips[-1] - goal) <= 1e-3
        np.testing.assert_allclose(p.tendon_lengths[-1], r.tendon_lengths(p.q[-1]), atol=1e-12)
        plans[conv] = (p, tips)
    # the paper robot is planned on its torsion-free twin: the same backbone motion
    (a, ta), (b, tb) = plans["torsion_free"], plans["paper"]
    assert a.q.shape == b.q.shape
    np.testing.assert_allclose(ta, tb, atol=1e-12)
    np.testing.assert_allclose(a.clearance, b.clearance, atol=1e-12)


def test_paper_robot_refusals_name_the_argument():
    paper = tdcr.Robot.uniform(2, 0.1, 0.004, convention="paper", stroke=(-0.01, 0.01))
    with pytest.raises(ValueError, match="robot: a paper-convention robot with stroke"):
        tdcr.plan_to(paper, np.zeros(4), [0.0, 0.02, 0.19])
    with pytest.raises(ValueError, match="goal: a tip pose"):
        tdcr.plan_to(tdcr.Robot.uniform(2, 0.1, 0.004, convention="paper"), np.zeros(4), np.eye(4))


def test_core_takes_one_options_dict():
    r = tdcr.Robot.uniform(2, 0.1, 0.004)
    g = np.array([2.0, 0.0, 0.0, 2.0])
    d = _core._plan_to(r, np.zeros(4), g, [], {"seed": 5})  # the rest: defaults
    assert d["success"] and d["seed"] == 5
    with pytest.raises(TypeError, match="bogus"):
        _core._plan_to(r, np.zeros(4), g, [], {"seed": 5, "bogus": 1})
    with pytest.raises(TypeError, match="time_limit"):
        _core._plan_to(r, np.zeros(4), g, [], {"time_limit": "soon"})
    with pytest.raises(ValueError, match="time_limit"):
        _core._plan_to(r, np.zeros(4), g, [], {"time_limit": -1.0})
    (b,) = _core._plan_to_batch(r, np.zeros((1, 4)), [g], [], {"seed": 5})
    assert np.array_equal(b["q"], d["q"])


def test_hard_scenes_are_feasible_by_construction_and_planned():
    hard = goal_scenes(3, 0, hard=True)
    assert [s.q0.tolist() for s in hard] != [s.q0.tolist() for s in goal_scenes(3, 0)]
    for s in hard:
        assert len(s.obstacles) >= 8
        assert s.reference_clearance >= 0.008
        assert s.robot.clearance(s.q_reference, s.obstacles, coordinates="curvature").min_clearance >= 0.008
        p = s.run(time_limit=2.0, seed=1)
        assert p.success, p.reason
        assert recheck(s, p) == ""
    again = goal_scenes(3, 0, hard=True)
    for a, b in zip(hard, again):
        assert np.array_equal(a.q0, b.q0) and np.array_equal(a.goal, b.goal)
        assert [(tuple(o.center), o.radius) for o in a.obstacles] == [(tuple(o.center), o.radius) for o in b.obstacles]
