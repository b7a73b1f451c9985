"""Minimal reproducers of the bugs found by the reliability suite (docs/reliability.md,
"Known bugs"). Each test states the contract. All of B1–B21 are fixed, so every test here is a
plain regression test. A newly found bug gets a reproducer marked ``@bug(...)`` (strict xfail)
and its id in ``OPEN_BUGS`` (tests/_fuzz_util.py), which lets the fuzz tests tolerate it; when it
is fixed the test XPASSes, which fails the run: then remove both.

Crashes and hangs run in a subprocess with a timeout, so they cannot take the suite down.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import tdcr

from _fuzz_util import assert_names

ROBOT = tdcr.Robot.uniform(3, 0.2, 0.015)
PAPER = tdcr.Robot.uniform(2, 0.2, 0.015, convention="paper")
Q = np.array([5.0, 0.3, 2.0, -1.0, 8.0, 2.5])


def bug(reason: str):
    return pytest.mark.xfail(strict=True, reason=reason)


def finite_or_value_error(f, *args, arg="q", **kwargs):
    """The contract: a finite result, or ValueError naming ``arg``."""
    try:
        out = f(*args, **kwargs)
    except ValueError as exc:
        assert_names(exc, arg)
        return
    arrays = [getattr(out, k) for k in ("yoshikawa", "condition")] if hasattr(out, "yoshikawa") else [out]
    assert all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays), out


def run_isolated(code: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout
    )


# --- B1: subnormal bend angle t = κℓ -------------------------------------------------------------
@pytest.mark.parametrize("call", ["forward", "jacobian", "backbone", "curvature", "frame_at_interior"])
def test_subnormal_bend_angle_gives_a_finite_result(call):
    r = tdcr.Robot.uniform(1, 1.0, 0.01)
    if call == "frame_at_interior":  # κℓ = 3e-12 is fine, but κ·s = 4e-324 at s = 2.2e-313 m
        finite_or_value_error(
            tdcr.Robot.uniform(1, 0.2, 0.015).frame_at, [1.6666666666666667e-11, 0.0], 2.2250738585e-313
        )
    elif call == "curvature":  # hypot(1e-323, 1e-323)·0.2 is the smallest subnormal as well
        finite_or_value_error(tdcr.Robot.uniform(1, 0.2, 0.015).forward, [1e-323, 1e-323], coordinates="curvature")
    else:
        finite_or_value_error(getattr(r, call), [5e-324, 0.0])


# --- B2: overflow of t = κℓ ----------------------------------------------------------------------
@pytest.mark.parametrize("coordinates", ["kappa_phi", "curvature"])
def test_overflowing_bend_angle_gives_a_finite_result_or_names_q(coordinates):
    if coordinates == "kappa_phi":
        finite_or_value_error(tdcr.Robot.uniform(1, 2.0, 0.05).forward, [1e308, 0.3])
    else:
        finite_or_value_error(tdcr.Robot.uniform(1, 0.2, 0.05).forward, [1.7e308, 0.85e308], coordinates="curvature")


# --- B3: paper frame differentiated in curvature coordinates near κ = 0 --------------------------------
def test_paper_curvature_jacobian_is_finite_at_subnormal_kappa():
    finite_or_value_error(PAPER.jacobian, [1e-310, 0.0, 4.5, 0.0], coordinates="curvature")


# --- B4: huge counts panic -------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
@pytest.mark.parametrize("call", ["backbone", "backbone_overflow", "disk_frames", "segment_disks"])
def test_huge_counts_are_refused_not_panicking(call):
    with pytest.raises((ValueError, MemoryError)):
        if call == "backbone":
            ROBOT.backbone(Q, 2**40)
        elif call == "backbone_overflow":
            ROBOT.backbone(Q, 2**62)
        elif call == "disk_frames":
            tdcr.Robot.uniform(1, 0.2, 0.01).disk_frames([1.0, 0.0], 2**40)
        else:
            tdcr.Robot.uniform(1, 0.2, 0.01, disks=2**40).disk_frames([1.0, 0.0])


def test_huge_workspace_is_refused_without_aborting_the_process():
    p = run_isolated("""
        import tdcr
        try:
            tdcr.workspace(tdcr.Robot.uniform(2, 0.2, 0.01), 2**40)
        except (ValueError, MemoryError) as exc:
            print("refused:", exc)
    """)
    assert p.returncode == 0 and "refused" in p.stdout, (p.returncode, p.stderr[-500:])


def test_workspace_capacity_overflow_is_refused():
    with pytest.raises((ValueError, MemoryError)):
        tdcr.workspace(tdcr.Robot.uniform(2, 0.2, 0.01), 2**62)


# --- B5: to_kappa_phi overflow -----------------------------------------------------------------------
def test_to_kappa_phi_is_finite_near_the_float_maximum():
    finite_or_value_error(tdcr.to_kappa_phi, [1.7e308, 1.7e308])


# --- B6: OverflowError for out-of-range integers --------------------------------------------------------
@pytest.mark.parametrize(
    "case",
    ["ik_seed_negative", "ik_seed_huge", "ik_max_iterations", "ik_restarts", "workspace_samples", "workspace_seed"],
)
def test_out_of_range_integers_are_value_errors_naming_the_argument(case):
    ik = tdcr.ik.inverse_kinematics
    target = [0.1, 0.0, 0.4]
    call, arg = {
        "ik_seed_negative": (lambda: ik(ROBOT, target, seed=-1), "seed"),
        "ik_seed_huge": (lambda: ik(ROBOT, target, seed=2**64), "seed"),
        "ik_max_iterations": (lambda: ik(ROBOT, target, max_iterations=2**70), "max_iterations"),
        "ik_restarts": (lambda: ik(ROBOT, target, restarts=2**70), "restarts"),
        "workspace_samples": (lambda: tdcr.workspace(ROBOT, 2**70), "samples"),
        "workspace_seed": (lambda: tdcr.workspace(ROBOT, 10, -1), "seed"),
    }[case]
    with pytest.raises((ValueError, TypeError)) as info:
        call()
    assert_names(info.value, arg)


# --- B7: IK position error overflows ----------------------------------------------------------------------
@pytest.mark.parametrize(
    "target", [[1.7e308] * 3, [1e300, -1e300, 0.0], [0.0, 0.0, 1.000001e150], [5e149, -5e149, 7e149]]
)
def test_ik_refuses_a_target_beyond_1e150_m(target):
    """B7 (fixed): a target farther than 1e150 m from the base is refused naming target (the
    distance of [1.7e308] * 3 is not even representable); within it, the error is the finite
    true distance."""
    with np.errstate(over="ignore"):
        far = float(np.hypot.reduce(np.asarray(target))) > 1e150
    if far:
        with pytest.raises(ValueError) as info:
            tdcr.ik.inverse_kinematics(ROBOT, target, max_iterations=5, restarts=0)
        assert_names(info.value, "target")
    else:
        res = tdcr.ik.inverse_kinematics(ROBOT, target, max_iterations=5, restarts=0)
        assert math.isfinite(res.position_error) and not res.converged
        tip = ROBOT.forward(res.q)[-1, :3, 3]
        assert res.position_error == pytest.approx(np.linalg.norm(np.asarray(target) - tip), rel=1e-15)


# --- B8: manipulability hangs --------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["paper_subnormal_kappa", "overflowing_bend"])
def test_manipulability_returns_at_extreme_bends(case):
    call = {
        "paper_subnormal_kappa": (
            "tdcr.manipulability(tdcr.Robot.uniform(2, 0.2, 0.015, convention='paper'), [5e-324, 0, 4.5, 0])"
        ),
        "overflowing_bend": "tdcr.manipulability(tdcr.Robot.uniform(1, 10.0, 0.05), [1e308, 0.0])",
    }[case]
    try:
        p = run_isolated(
            f"""
            import tdcr
            try:
                print({call})
            except ValueError as exc:
                print("refused:", exc)
        """,
            timeout=20,
        )
    except subprocess.TimeoutExpired:
        pytest.fail("manipulability did not return within 20 s")
    assert p.returncode == 0, p.stderr[-500:]


# --- B9: DCM step overflow ----------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["tip_velocity", "alpha"])
def test_dcm_step_overflow_names_the_argument(case):
    if case == "tip_velocity":
        finite_or_value_error(tdcr.dcm_step, ROBOT, Q, [1.7e308] * 3, arg="tip_velocity")
    else:
        finite_or_value_error(
            tdcr.dcm_step,
            ROBOT,
            Q,
            [0.1, 0, 0],
            points=[1],
            point_velocities=[[0, 1.0, 0]],
            alphas=[1e308],
            arg="alphas",
        )


# --- B10: plan_dcm's Python wrapper ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "case",
    [
        "complex_q0_curvature",
        "complex_q0_list",
        "complex_q0_array",
        "object_q0",
        "string_path",
        "string_dt",
        "fractional_point",
        "points_none",
        "obstacles_int",
        "robot_none",
    ],
)
def test_plan_dcm_validates_its_arguments(case):
    q = Q
    path = np.tile(ROBOT.forward(q)[-1, :3, 3], (3, 1))
    args = {"robot": ROBOT, "q0": q, "tip_path": path, "dt": 0.01}
    arg = {
        "complex_q0_curvature": ("q0", {"q0": tdcr.to_curvature(q) + 1j, "coordinates": "curvature"}),
        "complex_q0_list": ("q0", {"q0": [1j] * 6}),
        "complex_q0_array": ("q0", {"q0": np.zeros(6, complex)}),
        "object_q0": ("q0", {"q0": np.array([object()] * 6)}),
        "string_path": ("tip_path", {"tip_path": [["a"] * 3] * 3}),
        "string_dt": ("dt", {"dt": "0.01"}),
        "fractional_point": ("points", {"points": [1.5]}),
        "points_none": ("points", {"points": None}),
        "obstacles_int": ("obstacles", {"obstacles": 3}),
        "robot_none": ("robot", {"robot": None}),
    }[case]
    name, changes = arg
    args.update(changes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises((ValueError, TypeError)) as info:
            tdcr.plan_dcm(args.pop("robot"), args.pop("q0"), args.pop("tip_path"), **args)
    assert_names(info.value, name)


# --- B11: obstacle constructors -------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["complex_array", "complex_list", "strings", "complex_rotation"])
def test_obstacle_arguments_are_real_vectors(case):
    make, name = {
        "complex_array": (lambda: tdcr.Sphere(np.array([0.1j, 0, 0]), 0.1), "center"),
        "complex_list": (lambda: tdcr.Sphere([1j, 0, 0], 0.1), "center"),
        "strings": (lambda: tdcr.Capsule([0, 0, 0], ["x", "y", "z"], 0.1), "b"),
        "complex_rotation": (lambda: tdcr.Box([0, 0, 0], [1, 1, 1], np.eye(3) * (1 + 0j) + 1e-3j), "rotation"),
    }[case]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises((ValueError, TypeError)) as info:
            make()
    assert_names(info.value, name)


# --- B12: plan_dcm names q for q0 ---------------------------------------------------------------------------
def test_plan_dcm_names_q0_for_a_bad_start():
    robot = tdcr.Robot.uniform(1, 0.2, 0.015, disks=1)
    with pytest.raises(ValueError) as info:
        tdcr.plan_dcm(robot, [math.pi / 0.2 * 1.05, 0.0], np.tile([0.1, 0.0, 0.1], (3, 1)), dt=0.01)
    assert_names(info.value, "q0")


# --- B13: to_mjcf scalar options ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "option",
    [
        "timestep",
        "kp",
        "max_tension",
        "armature",
        "disk_thickness",
        "disk_mass",
        "disk_radius",
        "bending_stiffness",
        "damping",
    ],
)
@pytest.mark.parametrize(
    "value", ["x", "0.1", None, True, 1j, np.array([1.0]), [1.0, "x"], math.nan, -math.inf, 2**2000]
)
def test_to_mjcf_names_a_bad_option(option, value):
    """B13 (fixed): every numeric to_mjcf option goes through the shared real-scalar check (per item
    for the per-segment options): TypeError or ValueError naming the option."""
    if value is None and option in ("disk_radius", "damping"):
        return  # None is these options' default
    with pytest.raises((ValueError, TypeError)) as info:
        tdcr.Robot.uniform(2, 0.2, 0.01).to_mjcf(**{option: value})
    assert_names(info.value, option)


@pytest.mark.parametrize("option", ["timestep", "kp", "max_tension", "armature", "disk_thickness", "disk_mass"])
def test_to_mjcf_accepts_numpy_scalars(option):
    """numpy scalars and 0-d arrays are accepted and give the same XML as the float."""
    r = tdcr.Robot.uniform(2, 0.2, 0.01)
    v = 0.5 if option != "timestep" else 2.0**-10  # exact in float32
    xml = r.to_mjcf(**{option: v})
    assert r.to_mjcf(**{option: np.float32(v)}) == xml
    assert r.to_mjcf(**{option: np.array(v)}) == xml


# --- B14: manipulability NaN for a finite Jacobian --------------------------------------------------------
@pytest.mark.parametrize("kappa", [1.476773006643816e-189, 1.01e-150, 1e-140, 1e-120])
@pytest.mark.parametrize("kind", ["position", "hybrid"])
def test_manipulability_is_finite_for_a_finite_jacobian(kappa, kind):
    """B14 (fixed): the paper robot at κ ≈ 1e-140 in curvature coordinates has a finite
    Jacobian with ~1/κ entries; its small singular values are lost in their rounding, so it is
    numerically rank-deficient: yoshikawa = 0, condition = +inf (was NaN, or a ValueError
    claiming the Jacobian is not finite). Below κ = 1e-150 the Jacobian itself is refused
    (E17.2), naming q."""
    r = tdcr.Robot.uniform(3, 1e-6, 1e-9, convention="paper")
    q = np.array([499999999.99999994, 1.0, 499999999.99999994, 0.0, kappa, 0.0])
    if kappa < 1e-150:
        with pytest.raises(ValueError) as info:
            tdcr.manipulability(r, q, kind)
        assert_names(info.value, "q")
        return
    assert np.all(np.isfinite(r.jacobian(tdcr.to_curvature(q), coordinates="curvature")))
    out = tdcr.manipulability(r, q, kind)
    assert math.isfinite(out.yoshikawa) and out.yoshikawa >= 0
    assert out.condition >= 1 or math.isinf(out.condition)
    if kind == "hybrid":
        assert out.yoshikawa == 0.0 and out.condition == math.inf


# --- B15: plan_dcm with a far tip path --------------------------------------------------------------------
@pytest.mark.parametrize("case", ["error_overflows", "blames_damping", "far_within_bound", "tiny_dt"])
def test_plan_dcm_refuses_a_tip_path_beyond_1e150_m(case):
    """B15 (fixed): a tip path sample farther than 1e150 m from the base is refused naming
    tip_path (at 1e154 m the error |x_d − p| overflowed to inf, at 1e300 m the diverging
    integration blamed damping); closer far paths give finite errors; a velocity Δp/dt that
    overflows names tip_path too."""
    robot = tdcr.Robot.uniform(2, 0.2, 0.015)
    q0 = [3.0, 0.5, 2.0, 0.0]
    if case == "far_within_bound":
        # the path must start at the tip of q0, then leaves for far away
        path = np.full((3, 3), 5e149)
        path[0] = robot.forward(q0)[-1][:3, 3]
        plan = tdcr.plan_dcm(robot, q0, path, dt=0.01, gain=0.0)
        assert np.all(np.isfinite(plan.tip_position_error)), plan.tip_position_error
        assert not plan.success and plan.reason.startswith("the path leaves the reachable workspace")
        return
    path, kw = {
        "error_overflows": (np.full((3, 3), 1e154), {"gain": 0.0}),
        "blames_damping": (np.full((3, 3), 1e300), {}),
        "tiny_dt": (np.array([[0.0, 0.0, 0.3], [1e10, 0.0, 0.3]]), {"dt": 1e-300}),
    }[case]
    kw.setdefault("dt", 0.01)
    with pytest.raises(ValueError) as info:
        tdcr.plan_dcm(robot, q0, path, **kw)
    assert_names(info.value, "tip_path")


# --- Residuals of partly fixed bugs (found by the fuzz tests against the first fixes) ---------------------
def test_workspace_seed_none_is_named():
    """B6 (residual, fixed): workspace(robot, samples, seed=None) names seed."""
    with pytest.raises((ValueError, TypeError)) as info:
        tdcr.workspace(ROBOT, 1, None)
    assert_names(info.value, "seed")


@pytest.mark.parametrize("option", ["dt", "gain", "damping", "margin", "influence", "repulsion_speed", "alpha_max"])
@pytest.mark.parametrize(
    "value",
    [None, "x", "0.1", 1j, [1.0], np.array([1.0]), True, np.bool_(False), math.nan, math.inf, -math.inf, 2**2000],
)
def test_plan_dcm_scalar_options_are_real_numbers(option, value):
    """B10 (residual, fixed): plan_dcm's scalar options go through one real-scalar check: a
    TypeError naming the option for non-numbers (bools, strings, complex, sequences and arrays),
    a ValueError naming it for NaN, ±inf and ints beyond the float range."""
    path = np.tile(ROBOT.forward(Q)[-1, :3, 3], (3, 1))
    kw = {"dt": 0.01, option: value}
    expected = ValueError if isinstance(value, (float, int)) and not isinstance(value, bool) else TypeError
    with pytest.raises(expected) as info:
        tdcr.plan_dcm(ROBOT, Q, path, **kw)
    assert_names(info.value, option)


@pytest.mark.parametrize("value", [np.float64(0.02), np.int64(1), np.array(0.05), 3])
def test_plan_dcm_accepts_numpy_scalars(value):
    """numpy scalars and 0-d arrays are real numbers: accepted, with the float's result."""
    path = np.tile(ROBOT.forward(Q)[-1, :3, 3], (3, 1))
    a = tdcr.plan_dcm(ROBOT, Q, path, dt=0.01, gain=value)
    b = tdcr.plan_dcm(ROBOT, Q, path, dt=0.01, gain=float(value))
    assert np.array_equal(a.q, b.q)


def test_plan_dcm_influence_must_exceed_margin():
    path = np.tile(ROBOT.forward(Q)[-1, :3, 3], (3, 1))
    with pytest.raises(ValueError) as info:
        tdcr.plan_dcm(ROBOT, Q, path, dt=0.01, margin=0.5)
    assert_names(info.value, "margin")
    assert_names(info.value, "influence")


@pytest.mark.parametrize("value", ["no", "False", 2, 0, None, np.array([True])])
def test_plan_dcm_hold_orientation_must_be_bool(value):
    """B10 (residual, fixed): hold_orientation is a bool, not a truth test ("no" held the
    orientation)."""
    path = np.tile(ROBOT.forward(Q)[-1, :3, 3], (3, 1))
    with pytest.raises(TypeError) as info:
        tdcr.plan_dcm(ROBOT, Q, path, dt=0.01, hold_orientation=value)
    assert_names(info.value, "hold_orientation")


def test_plan_dcm_hold_orientation_accepts_numpy_bool():
    path = np.tile(ROBOT.forward(Q)[-1, :3, 3], (3, 1))
    plan = tdcr.plan_dcm(ROBOT, Q, path, dt=0.01, hold_orientation=np.bool_(True))
    assert plan.hold_orientation is True and np.all(np.isfinite(plan.tip_orientation_error))


@pytest.mark.parametrize("case", ["sphere_center", "box_rotation"])
def test_obstacle_ragged_vectors_are_named(case):
    """B11 (residual, fixed): a ragged list for an obstacle vector is a ValueError naming it."""
    make, name = {
        "sphere_center": (lambda: tdcr.Sphere([[1, 1, 1], [1, 1, 1, 1]], 0.1), "center"),
        "box_rotation": (lambda: tdcr.Box([0, 0, 0], [1, 1, 1], [[1, 0, 0], [0, 1]]), "rotation"),
    }[case]
    with pytest.raises(ValueError) as info:
        make()
    assert_names(info.value, name)


def test_dcm_step_overflow_names_tip_velocity():
    """B9 (residual, fixed): an overflowing step caused by tip_velocity names tip_velocity."""
    with pytest.raises(ValueError) as info:
        tdcr.dcm_step(ROBOT, Q, [0.0, 1.7976931348623157e308, 0.0])
    assert_names(info.value, "tip_velocity")


# --- B20: actuation_jacobian of vanishing lengths ------------------------------------------------------------
@pytest.mark.parametrize("method", ["actuation_jacobian", "tendon_jacobian", "configuration"])
def test_vanishing_lengths_give_finite_jacobians_or_are_refused(method):
    """B20 (fixed): lengths that (nearly) vanish pass a large tolerance; their configuration is
    finite (degree-0 homogeneous in the lengths: the straight robot), while the Jacobians, of
    order 1/Σl, overflow and are refused as infeasible, naming lengths."""
    robot = tdcr.Robot.uniform(1, 0.2, 0.015)
    kw = {"coordinates": "curvature"} if method == "actuation_jacobian" else {}
    finite_or_value_error(getattr(robot, method), [1e-310] * 3, tolerance=10.0, arg="lengths", **kw)
    if method != "configuration":
        with pytest.raises(ValueError) as info:
            getattr(robot, method)([1e-310] * 3, tolerance=10.0, **kw)
        assert_names(info.value, "lengths")
        assert "infeasible" in str(info.value)


# --- B21: IK names q for q0 ------------------------------------------------------------------------------------
@pytest.mark.parametrize("coordinates", ["curvature", "kappa_phi"])
def test_ik_and_plan_dcm_name_q0_for_an_out_of_range_start(coordinates):
    """B21 (fixed): an out-of-range q0 (|q|·max(ℓ, 1) > 1e15, from the B2 fix) is refused naming
    q0, by inverse_kinematics and by plan_dcm."""
    with pytest.raises(ValueError) as info:
        tdcr.ik.inverse_kinematics(ROBOT, [0.1, 0.0, 0.4], [1e150, 1e150] * 3, coordinates=coordinates)
    assert_names(info.value, "q0")
    with pytest.raises(ValueError) as info:
        tdcr.plan_dcm(ROBOT, [1e150, 1e150] * 3, np.tile([0.1, 0.0, 0.4], (3, 1)), dt=0.01, coordinates=coordinates)
    assert_names(info.value, "q0")


# --- B22: task priority's rank-deficient point stack ---------------------------------------------------------
def test_task_priority_realises_a_feasible_k1_point_task_exactly():
    """B22 (fixed): a k = 1 point makes J_1 N rank 2 (3 rows), which the step solved with
    nalgebra's SVD; on some of these matrices that SVD is off by up to 31 % (U Σ Vᵀ against the
    matrix), and the feasible point task Ṗ_1 = J_1·q̇_ref was missed by up to 5.6e-3 relative
    over these 200 configurations. The rank-revealing QR meets it to rounding, and the tip task
    stays exact."""
    robot = tdcr.Robot.uniform(4, 0.2, 0.015)
    rng = np.random.default_rng(22)
    for _ in range(200):
        q, qref = rng.uniform(-8.0, 8.0, 8), rng.uniform(-8.0, 8.0, 8)
        jt = robot.jacobian(q, coordinates="curvature")[:3]
        j1 = robot.jacobian(q, 1, coordinates="curvature")[:3]
        pv = j1 @ qref
        qd = tdcr.dcm_step(
            robot, q, jt @ qref, points=[1], point_velocities=[pv], method="task_priority", coordinates="curvature"
        )
        assert np.linalg.norm(j1 @ qd - pv) <= 1e-10 * np.linalg.norm(pv)
        assert np.linalg.norm(jt @ qd - jt @ qref) <= 1e-10 * np.linalg.norm(jt @ qref)
