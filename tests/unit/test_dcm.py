"""DCM step and planner (paper §IV, eq 56 with ERRATA E15, E16, E18), checked against numpy
re-derivations, the stability property, and the paper's experiments."""

import dataclasses

import numpy as np
import pytest

import tdcr

M = 6
ROBOT = tdcr.Robot.uniform(M, 0.2, 0.015, radius=0.02)


def bent(rng, m=M):
    q = np.empty(2 * m)
    q[0::2] = rng.uniform(0.5, 4.0, m)
    q[1::2] = rng.uniform(-np.pi, np.pi, m)
    return q


def numpy_dcm(robot, q, xd, points, pv, alphas, task, damping, method):
    """Eq (56) / the task-priority form, written directly with numpy from robot.jacobian."""
    n = robot.n_config
    J = robot.jacobian(q, kind="hybrid")
    J = J[:3] if task == "position" else J

    def pinv(A):
        return A.T @ np.linalg.solve(A @ A.T + damping**2 * np.eye(A.shape[0]), np.eye(A.shape[0]))

    Jp = pinv(J)
    N = np.eye(n) - Jp @ J
    qd = Jp @ xd
    Jk = [robot.jacobian(q, point=k, kind="hybrid")[:3] for k in points]  # zero-padded already
    if method == "paper":
        # θ̇_k-point = J_k⁺ Ṗ_k on the first 2k entries, zero-padded (E15, C.6)
        v = np.zeros(n)
        for Jki, k, p, a in zip(Jk, points, pv, alphas):
            v[: 2 * k] += a * pinv(Jki[:, : 2 * k]) @ p
        return qd + N @ v
    Js = np.vstack(Jk)
    target = np.concatenate([a * p for p, a in zip(pv, alphas)]) - Js @ qd
    return qd + N @ (pinv(Js @ N) @ target)


@pytest.mark.parametrize("task", ["position", "pose"])
@pytest.mark.parametrize("method", ["paper", "task_priority"])
def test_primary_task_is_exact_for_any_alphas_and_points(task, method):
    rng = np.random.default_rng(1)
    for _ in range(40):
        q = bent(rng)
        xd = rng.normal(size=3 if task == "position" else 6) * 0.05
        s = int(rng.integers(0, 3))
        points = sorted(rng.choice(np.arange(1, M), size=s, replace=False).tolist())
        pv = rng.normal(size=(s, 3)) * 0.05
        alphas = rng.uniform(-5, 5, size=s)
        qd = tdcr.dcm_step(ROBOT, q, xd, points=points, point_velocities=pv, alphas=alphas, task=task, method=method)
        J = ROBOT.jacobian(q, kind="hybrid")
        J = J[:3] if task == "position" else J
        assert np.linalg.norm(J @ qd - xd) <= 1e-9 * max(np.linalg.norm(xd), 1e-12)


@pytest.mark.parametrize("method", ["paper", "task_priority"])
@pytest.mark.parametrize("task", ["position", "pose"])
def test_matches_numpy_rederivation(method, task):
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = bent(rng)
        xd = rng.normal(size=3 if task == "position" else 6) * 0.05
        points = [2, 4] if task == "position" else [3]
        pv = rng.normal(size=(len(points), 3)) * 0.05
        alphas = rng.uniform(0.5, 3, size=len(points))
        got = tdcr.dcm_step(ROBOT, q, xd, points=points, point_velocities=pv, alphas=alphas, task=task, method=method)
        want = numpy_dcm(ROBOT, q, xd, points, pv, alphas, task, 0.0, method)
        assert np.allclose(got, want, rtol=1e-7, atol=1e-9 * np.abs(want).max())


def test_null_space_property():
    """J(I − J⁺J)v = 0 for all v: the secondary term never disturbs the tip."""
    rng = np.random.default_rng(3)
    q = bent(rng)
    J = ROBOT.jacobian(q)[:3]
    Jp = np.linalg.pinv(J)
    for _ in range(10):
        v = rng.normal(size=2 * M)
        assert np.linalg.norm(J @ (np.eye(2 * M) - Jp @ J) @ v) < 1e-12 * np.linalg.norm(v)
    # and through dcm_step: the difference of two steps with different point tasks is in N(J)
    a = tdcr.dcm_step(ROBOT, q, [0.0, 0.0, 0.01])
    b = tdcr.dcm_step(ROBOT, q, [0.0, 0.0, 0.01], points=[3], point_velocities=[[0.1, 0, 0]], alphas=[4.0])
    assert np.linalg.norm(J @ (b - a)) < 1e-12


def test_task_priority_realises_the_point_velocity_and_paper_does_not():
    """E18: with full row rank of the stacked Jacobian, task priority reaches α_k Ṗ_k exactly."""
    rng = np.random.default_rng(4)
    worst_tp, paper_resid = 0.0, []
    for _ in range(30):
        q = bent(rng)
        xd = rng.normal(size=3) * 0.02
        pv = rng.normal(size=(1, 3)) * 0.02
        stacked = np.vstack([ROBOT.jacobian(q)[:3], ROBOT.jacobian(q, point=3)[:3]])
        assert np.linalg.matrix_rank(stacked) == 6
        Jk = ROBOT.jacobian(q, point=3)[:3]
        qd = tdcr.dcm_step(ROBOT, q, xd, points=[3], point_velocities=pv, method="task_priority")
        worst_tp = max(worst_tp, np.linalg.norm(Jk @ qd - pv[0]) / np.linalg.norm(pv[0]))
        qp = tdcr.dcm_step(ROBOT, q, xd, points=[3], point_velocities=pv, method="paper")
        paper_resid.append(np.linalg.norm(Jk @ qp - pv[0]) / np.linalg.norm(pv[0]))
    assert worst_tp < 1e-8
    assert np.median(paper_resid) > 1e-3  # eq (56) only projects; the point does not follow


def test_hybrid_rows_not_spatial_rows_track_the_tip():
    """E16: feeding the tip velocity to the spatial rows gives the wrong tip velocity."""
    q = bent(np.random.default_rng(5))
    xd = np.array([0.01, -0.02, 0.005])
    qd = tdcr.dcm_step(ROBOT, q, xd)
    Js = ROBOT.jacobian(q, kind="spatial")[:3]
    assert np.linalg.norm(ROBOT.jacobian(q)[:3] @ qd - xd) < 1e-12
    assert np.linalg.norm(Js @ qd - xd) > 1e-3


def test_straight_arm_needs_damping():
    q = np.zeros(2 * M)
    with pytest.raises(ValueError, match="damping"):
        tdcr.dcm_step(ROBOT, q, [0.01, 0.0, 0.0])
    qd = tdcr.dcm_step(ROBOT, q, [0.01, 0.0, 0.0], damping=1e-3, coordinates="curvature")
    assert np.all(np.isfinite(qd))
    J = ROBOT.jacobian(q, coordinates="curvature")[:3]
    assert np.linalg.norm(J @ qd - [0.01, 0, 0]) < 1e-4  # DLS: close, not exact


def test_inputs_are_not_mutated():
    q = bent(np.random.default_rng(6))
    xd = np.array([0.0, 0.01, 0.0])
    pv = np.array([[0.01, 0.0, 0.0]])
    copies = [a.copy() for a in (q, xd, pv)]
    tdcr.dcm_step(ROBOT, q, xd, points=[2], point_velocities=pv)
    for a, b in zip((q, xd, pv), copies):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(tip_velocity=[0.0, 0.0]), "tip_velocity"),
        (dict(tip_velocity=[0.0, 0.0, 0.0], task="pose"), "tip_velocity"),
        (dict(q=np.zeros(5)), "q"),
        (dict(q=np.full(12, np.nan)), "q"),
        (dict(points=[0], point_velocities=[[0, 0, 0]]), "point"),
        (dict(points=[M], point_velocities=[[0, 0, 0]]), "point"),
        (dict(points=[2]), "point_velocities"),
        (dict(points=[2], point_velocities=[[0, 0]]), "point_velocities"),
        (dict(points=[2], point_velocities=[[0, 0, 0]], alphas=[1.0, 2.0]), "alphas"),
        (dict(method="pseudo"), "method"),
        (dict(task="orientation"), "task"),
        (dict(damping=-1.0), "damping"),
    ],
)
def test_bad_step_input(kwargs, match):
    args = dict(q=bent(np.random.default_rng(7)), tip_velocity=[0.0, 0.0, 0.01])
    args.update(kwargs)
    q, xd = args.pop("q"), args.pop("tip_velocity")
    with pytest.raises((ValueError, TypeError), match=match):
        tdcr.dcm_step(ROBOT, q, xd, **args)


# ---- the paper's experiments -------------------------------------------------------------


@pytest.fixture(scope="module")
def figures():
    out = {}
    for name in tdcr.scenarios.NAMES:
        sc = tdcr.scenarios.get(name)
        out[name] = (sc, sc.run())
    return out


def test_fig4_tracks_the_line(figures):
    sc, plan = figures["fig4"]
    assert sc.robot.n_segments == 5 and not sc.obstacles
    assert plan.max_tip_position_error < 1e-4
    # the target is a straight line along z
    d = sc.tip_path - sc.tip_path[0]
    assert np.allclose(d[:, :2], 0.0, atol=1e-15) and abs(d[-1, 2]) > 0.1


@pytest.mark.parametrize("name", ["fig5", "fig6"])
def test_obstacle_figures(figures, name):
    sc, plan = figures[name]
    assert sc.hold_orientation and sc.points
    assert sc.robot.n_segments == (5 if name == "fig5" else 6)
    m = tdcr.scenarios.metrics(plan)
    assert m["max_tip_position_error_m"] < 1e-4
    assert m["max_tip_orientation_error_deg"] < 0.1
    assert m["min_clearance_m"] > 0 and not plan.collided
    baseline = sc.run(alphas=[0.0] * len(sc.points))
    assert baseline.collided and baseline.min_clearance < 0


def test_fig5_characteristic_point_and_fig6_point():
    assert tdcr.scenarios.fig5().points == (2,)
    sc6 = tdcr.scenarios.fig6()
    assert sc6.points == (sc6.robot.n_segments - 1,)
    assert len(sc6.obstacles) == 3


def test_plan_records_consistent_fields(figures):
    sc, plan = figures["fig5"]
    T = plan.t.shape[0]
    assert plan.q.shape == (T, sc.robot.n_config)
    assert plan.tendon_lengths.shape == (T, sc.robot.n_tendons)
    assert plan.alphas.shape == (T, 1)
    # tendon lengths are the base-referenced lengths of the recorded configurations
    for i in (0, T // 2, T - 1):
        assert np.allclose(plan.tendon_lengths[i], sc.robot.tendon_lengths(plan.q[i], "base"), atol=1e-12)
    # the tip error is |target − FK(q)|
    tips = sc.robot.forward(plan.q)[:, -1, :3, 3]
    assert np.allclose(np.linalg.norm(tips - plan.target, axis=1), plan.tip_position_error, atol=1e-12)
    with pytest.raises(ValueError, match="read-only"):
        plan.q[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.collided = True


def test_planner_does_not_drift_open_loop_would():
    sc = tdcr.scenarios.fig4()
    closed = sc.run()
    weak = sc.run(gain=0.0)
    assert closed.max_tip_position_error < weak.max_tip_position_error


def test_random_scenes_robustness():
    """On scenes it was not tuned on: ≥ 95 % keep the tip within 1 mm at every sample (the
    worst sample, not the last), never collide and reach no limit; Plan.success says the
    same (its independent re-check is in test_plan_verdict.py)."""
    ok = 0
    n = 60
    for seed in range(1000, 1000 + n):
        plan = tdcr.scenarios.random(seed).run()
        good = plan.max_tip_position_error < 1e-3 and plan.min_clearance > 0 and plan.clip_count == 0
        assert plan.success == good, plan.reason
        ok += good
    assert ok >= 0.95 * n


def test_fixed_and_scheduled_alphas():
    sc = tdcr.scenarios.fig5()
    T = sc.tip_path.shape[0]
    fixed = sc.run(alphas=[3.0])
    sched = sc.run(alphas=np.full((T, 1), 3.0))
    assert np.allclose(fixed.q, sched.q)
    # the recorded α is the one used: 3 while the obstacle acts on the point, 0 beyond it
    assert set(np.unique(fixed.alphas)) <= {0.0, 3.0} and np.any(fixed.alphas == 3.0)


@pytest.mark.parametrize(
    "override, match",
    [
        (dict(dt=0.0), "dt"),
        (dict(dt=-0.01), "dt"),
        (dict(points=(0,)), "point"),
        (dict(points=(7,)), "point"),
        (dict(alphas=[1.0, 2.0]), "alphas"),
        (dict(alphas="sometimes"), "alphas"),
    ],
)
def test_bad_plan_input(override, match):
    sc = tdcr.scenarios.fig5()
    with pytest.raises((ValueError, TypeError), match=match):
        sc.run(**override)


def test_bad_paths_and_obstacles():
    sc = tdcr.scenarios.fig5()
    path = np.array(sc.tip_path)
    path[10, 1] = np.nan
    with pytest.raises(ValueError, match="tip_path"):
        tdcr.plan_dcm(sc.robot, sc.q0, path, dt=0.01)
    with pytest.raises(ValueError, match="tip_path"):
        tdcr.plan_dcm(sc.robot, sc.q0, path[:, :2], dt=0.01)
    with pytest.raises(ValueError, match="q0"):
        tdcr.plan_dcm(sc.robot, sc.q0[:-1], sc.tip_path, dt=0.01)
    with pytest.raises(ValueError, match="radius"):
        tdcr.Sphere([0, 0, 0], -0.1)
    with pytest.raises(TypeError, match="obstacles"):
        tdcr.plan_dcm(sc.robot, sc.q0, sc.tip_path, dt=0.01, obstacles=[(0, 0, 0)])


def test_stroke_and_curvature_limits_are_respected_and_recorded():
    sc = tdcr.scenarios.fig4()
    free = sc.run()
    straight = np.array([s.length for s in sc.robot.segments]).cumsum().repeat(3)
    change = np.abs(free.tendon_lengths - straight).reshape(len(free.t), -1, 3).max(axis=2)
    start, used = change[0], change.max(axis=0)
    assert np.any(used > start * 1.05)
    # stroke ranges that hold at the start but are tighter than the free motion needs
    lim = np.where(used > start, start + 0.5 * (used - start), used + 1e-3)
    segs = [
        tdcr.Segment(s.length, s.tendon_radius, radius=s.radius, stroke=(-lim[i], lim[i]))
        for i, s in enumerate(sc.robot.segments)
    ]
    limited = tdcr.Robot(segs)
    q0 = sc.q0
    plan = tdcr.plan_dcm(limited, q0, sc.tip_path, dt=sc.dt, damping=1e-3, method="paper")
    change = np.abs(plan.tendon_lengths - straight)
    assert np.all(change <= np.repeat(lim, 3) + 1e-9)
    assert plan.clip_count > 0 and plan.clip_count == int(plan.clipped.sum())
    # method="qp" damps the approach to the stroke limits instead of saturating at them
    plan = tdcr.plan_dcm(limited, q0, sc.tip_path, dt=sc.dt, damping=1e-3, method="qp")
    assert np.all(np.abs(plan.tendon_lengths - straight) <= np.repeat(lim, 3) + 1e-9)
    assert plan.clip_count == 0 and not plan.success  # the tip cannot follow: it says so
    # curvature limits
    kmax = 0.9 * np.abs(free.q_kappa_phi()[:, 0::2]).max()
    segs = [tdcr.Segment(s.length, s.tendon_radius, radius=s.radius, max_curvature=kmax) for s in sc.robot.segments]
    plan = tdcr.plan_dcm(tdcr.Robot(segs), q0, sc.tip_path, dt=sc.dt, damping=1e-3, method="paper")
    assert np.abs(plan.q_kappa_phi()[:, 0::2]).max() <= kmax * (1 + 1e-12)
    assert plan.clip_count > 0
    plan = tdcr.plan_dcm(tdcr.Robot(segs), q0, sc.tip_path, dt=sc.dt, damping=1e-3, method="qp")
    assert np.abs(plan.q_kappa_phi()[:, 0::2]).max() <= kmax * (1 + 1e-12)


def test_start_outside_the_limits_is_refused():
    sc = tdcr.scenarios.fig4()
    kmax = 0.5 * np.abs(sc.q0[0::2]).max()
    segs = [tdcr.Segment(s.length, s.tendon_radius, max_curvature=kmax) for s in sc.robot.segments]
    with pytest.raises(ValueError, match="q0"):
        tdcr.plan_dcm(tdcr.Robot(segs), sc.q0, sc.tip_path, dt=sc.dt)
    segs = [tdcr.Segment(s.length, s.tendon_radius, stroke=(-1e-4, 1e-4)) for s in sc.robot.segments]
    with pytest.raises(ValueError, match="stroke"):
        tdcr.plan_dcm(tdcr.Robot(segs), sc.q0, sc.tip_path, dt=sc.dt)
