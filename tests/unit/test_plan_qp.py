"""method="qp" (whole-arm avoidance with velocity dampers) on scenes that are
feasible by construction, judged by an independent re-check of every sample.

The re-check uses only public pieces: ``robot.forward`` for the tip, dense ``robot.backbone``
samples with each obstacle's distance written here in numpy for the clearance. Speed is
measured in ``benchmarks/planner.py``, not here.
"""

import functools

import numpy as np
import pytest

import tdcr
from tdcr import scenarios

N_SCENES = 100
DENSE = 100  # backbone samples per segment: ≤ 1 mm spacing on the 0.1 m segments


def distance(o, p):
    """Signed distance (m) of points p (..., 3) from a sphere or capsule o."""
    if isinstance(o, tdcr.Sphere):
        return np.linalg.norm(p - np.asarray(o.center), axis=-1) - o.radius
    a, b = np.asarray(o.a), np.asarray(o.b)
    e = b - a
    u = np.clip(((p - a) @ e) / (e @ e), 0.0, 1.0)
    return np.linalg.norm(p - (a + u[..., None] * e), axis=-1) - o.radius


def clearance_of(robot, q_kappa_phi, obstacles):
    """(T,) smallest clearance of the sampled backbone over the obstacles (m); the sampled
    minimum is ≥ the exact one and within half a spacing (0.5 mm) of it."""
    pts = robot.backbone(np.atleast_2d(q_kappa_phi), DENSE)
    outer = robot.segments[0].radius  # the generated robots are uniform
    d = np.stack([distance(o, pts) for o in obstacles]).min(axis=0) - outer
    return d.min(axis=1)


def recheck(plan):
    """(max tip error over every sample, min clearance over every sample), independently."""
    qk = plan.q_kappa_phi()
    tips = plan.robot.forward(qk)[:, -1, :3, 3]
    err = np.linalg.norm(tips - plan.target, axis=1)
    return float(err.max()), float(clearance_of(plan.robot, qk, plan.obstacles).min())


@functools.cache
def scene(seed, dt=0.02):
    return scenarios.generate(seed, dt=dt)


def test_generated_scenes_are_feasible_by_construction():
    """The reference motion follows the tip path exactly and keeps ≥ 8 mm of clearance; the
    tip-only plan collides; the same seed gives the same scene."""
    for seed in range(8):
        s = scene(seed)
        assert 1 <= len(s.obstacles) <= 3
        qk = tdcr.to_kappa_phi(s.q_reference)
        tips = s.robot.forward(qk)[:, -1, :3, 3]
        assert np.abs(tips - s.tip_path).max() < 1e-12
        assert np.allclose(s.q0, qk[0])
        assert clearance_of(s.robot, qk, s.obstacles).min() >= scenarios.CLEARANCE
        free = s.run(method="paper")
        assert free.collided and not free.success
        assert free.max_tip_position_error < 1e-3  # it follows the tip, through the obstacles
    a, b = scenarios.generate(3), scene(3)
    assert np.array_equal(a.tip_path, b.tip_path) and repr(a.obstacles) == repr(b.obstacles)
    kinds = {type(o) for seed in range(8) for o in scene(seed).obstacles}
    assert kinds == {tdcr.Sphere, tdcr.Capsule}


def test_scene_generator_clearance_is_exact():
    """The generator's reference clearance is the exact backbone clearance (≤ the dense sampled
    one, within half a spacing), and every obstacle below the size cap is as large as the
    reference allows: its own clearance is exactly CLEARANCE."""
    checked = []
    for seed in (0, 12):  # two spheres below the cap; a capsule below it and a capped sphere
        s = scene(seed)
        qk = tdcr.to_kappa_phi(s.q_reference)
        sampled = clearance_of(s.robot, qk, s.obstacles).min()
        assert s.reference_clearance <= sampled + 1e-12
        assert sampled - s.reference_clearance < 0.6e-3
        per = s.robot.clearance(s.q_reference, s.obstacles, coordinates="curvature").clearance.min(axis=0)
        assert abs(s.reference_clearance - per.min()) < 1e-15
        for o, c in zip(s.obstacles, per):
            if o.radius < 0.02:
                assert abs(c - scenarios.CLEARANCE) < 1e-12, (o, c)
                checked.append(type(o).__name__)
    assert sorted(checked) == ["Capsule", "Sphere", "Sphere"]


def test_qp_succeeds_on_generated_scenes():
    """≥ 95 % of 100 scenes succeed by the independent re-check (max tip error over the whole
    motion ≤ 1 mm, clearance > 0 at every sample), and Plan.success agrees on every scene."""
    good, report = 0, []
    for seed in range(N_SCENES):
        plan = scene(seed).run(method="qp")
        err, clear = recheck(plan)
        ok = err <= 1e-3 and clear > 0.0
        good += ok
        # the plan's own numbers: exact clearance ≤ sampled, within half a spacing
        assert plan.min_clearance <= clear + 1e-12
        assert clear - plan.min_clearance < 0.6e-3
        assert abs(plan.max_tip_position_error - err) < 1e-9
        assert plan.success == ok, (seed, plan.reason, err, clear)
        if not ok:
            report.append((seed, plan.reason))
    assert good >= 95, report


def test_paper_verdict_agrees_on_generated_scenes():
    """Plan.success of the paper method (tip-only, and with every interior frame as a
    characteristic point) agrees with the re-check too."""
    for seed in range(10):
        s = scene(seed)
        m = s.robot.n_segments
        for points in ((), tuple(range(1, m))):
            plan = s.run(method="paper", points=points)
            err, clear = recheck(plan)
            if abs(clear) < 0.6e-3:
                continue  # too close to contact to tell by sampling
            assert plan.success == (err <= 1e-3 and clear > 0.0), (seed, points, plan.reason)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dt_independence(seed):
    """The same continuous scene sampled at dt = 0.02, 0.01 and 0.005 s succeeds alike, and
    the motions agree at the common times."""
    plans = [scene(seed, dt).run(method="qp") for dt in (0.02, 0.01, 0.005)]
    for p in plans:
        assert p.success, p.reason
        err, clear = recheck(p)
        assert err <= 1e-3 and clear > 0.0
    q = [p.q_curvature() for p in plans]
    assert np.abs(q[0] - q[1][::2]).max() < 0.05
    assert np.abs(q[0] - q[2][::4]).max() < 0.05


def test_obstacle_on_the_tip_path_fails():
    """A sphere on the tip path itself: no motion both follows the path and keeps clear, and
    the plan says so."""
    s = scene(0)
    mid = s.tip_path[len(s.tip_path) // 2]
    plan = s.run(method="qp", obstacles=(tdcr.Sphere(tuple(mid), 0.01),))
    assert not plan.success
    assert "tracking lost" in plan.reason or "QP relaxed" in plan.reason, plan.reason
    err, clear = recheck(plan)
    assert err > 1e-3 or clear <= 0.0


def test_qp_keeps_the_safety_distance_where_paper_collides():
    """The README's 4-segment scene: the tip-only plan collides; qp follows the tip within
    1 mm and keeps (most of) the damper safety distance."""
    robot = tdcr.Robot.uniform(4, 0.1, 0.008, radius=0.012, max_curvature=30)
    q0 = np.array([3, 0, 3, 0, 2, 0, 2, 0.0])
    tip0 = robot.forward(q0)[-1][:3, 3]
    u = np.linspace(0.0, 1.0, 501)
    path = tip0 + (u**3 * (10 - 15 * u + 6 * u**2))[:, None] * np.array([0.0, 0.05, 0.0])
    free = tdcr.plan_dcm(robot, q0, path, dt=0.01, method="paper")
    fr = robot.forward(free.q[-1])
    p2, x2, p3, x3 = fr[2][:3, 3], fr[2][:3, 0], fr[3][:3, 3], fr[3][:3, 0]
    c3 = p3 + 0.014 * x3
    obs = (tdcr.Sphere(tuple(p2 - 0.016 * x2), 0.006), tdcr.Capsule(tuple(c3), tuple(c3 + 0.03 * x3), 0.004))
    tip_only = tdcr.plan_dcm(robot, q0, path, dt=0.01, obstacles=obs, method="paper")
    assert tip_only.collided and not tip_only.success
    plan = tdcr.plan_dcm(robot, q0, path, dt=0.01, obstacles=obs, method="qp")
    assert plan.success, plan.reason
    err, clear = recheck(plan)
    # the dampers hold d_s = 2 mm in continuous time; the integration keeps most of it
    assert err < 1e-3 and clear > 0.0015


def test_bad_input_names_the_argument():
    s = scene(0)
    cases = [
        (dict(approach_speed=-1.0), ValueError, "approach_speed"),
        (dict(approach_speed=float("nan")), ValueError, "approach_speed"),
        (dict(damper_influence=0.0), ValueError, "damper_influence"),
        (dict(damper_safety=0.05), ValueError, "damper_safety"),
        (dict(damper_safety=-0.001), ValueError, "damper_safety"),
        (dict(damping=0.0), ValueError, "damping"),
        (dict(approach_speed="fast"), TypeError, "approach_speed"),
    ]
    for kw, exc, name in cases:
        with pytest.raises(exc, match=name):
            s.run(method="qp", **kw)
    with pytest.raises(ValueError, match="method"):
        s.run(method="qpp")
    with pytest.raises(ValueError, match="seed"):
        scenarios.generate(-1)
    with pytest.raises(ValueError, match="dt"):
        scenarios.generate(0, dt=0.03)
    with pytest.raises(ValueError, match="n_obstacles"):
        scenarios.generate(0, n_obstacles=4)
