"""MuJoCo bridge faults, with mujoco really installed (complements tests/integration/test_mujoco.py).

tests/integration/test_mujoco.py already covers: buckling tensions under Newton (``unstable``), MuJoCo's
silent reset to qpos0 (``mjWARN_BADQACC``), length targets ±5 mm off (``infeasible``), zero
stiffness under tension (method ``none``), and the iteration (``max_iter=1``) and step
(``max_steps=10``) limits. Added here:

* unstable actuation through the *simulation* path and the ``auto`` fallback, and under
  gravity; NaN, ±inf and out-of-ctrlrange controls written into ``data.ctrl`` directly (not
  solved, the reason names the control; B19, fixed: MuJoCo clamped them silently);
* zero stiffness for length actuation, for one segment of two, and through every method;
* length targets tdcr itself finds infeasible (κR ≥ 1, shrunk, stretched, one tendon short):
  not converged, and the reason says so;
* the wall-time limit: honoured by Newton's method and the simulation on a small chain, and a
  limit of 1 ns returns at once; on a large chain (6 × 40 disks, tens of ms per step) within
  the limit plus one unit of work (B16, fixed: it was checked only every 50 steps and per
  whole Jacobian). These run on a virtual clock that counts the MuJoCo work done (fixed cost
  per call), not on the machine's clock, so load cannot fail them;
* never a false convergence: over seeded random and extreme inputs, every converged result
  is re-checked independently with a fresh ``MjData`` — the residual, the stiffness (central
  differences on the joint manifold, symmetrised, positive definite) and, for length targets,
  the tendon lengths;
* option validation (B17, fixed: ``max_iter`` and ``max_steps`` must be integers ≥ 1; the
  tolerances and the time limit finite and > 0; all named).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import tdcr
from tdcr.mujoco import MujocoChain, compare, solve_equilibrium

from _fuzz_util import assert_names

# Virtual cost (s) of each MuJoCo call the solver makes, per call (mj_step: per step); the
# clock of VirtualClock advances by these and nothing else.
WORK_COST = {
    "mj_step": 0.02,
    "mj_forward": 0.005,
    "mj_kinematics": 0.001,
    "mj_comPos": 0.001,
    "mj_tendon": 0.001,
    "mj_transmission": 0.001,
    "mj_fwdVelocity": 0.001,
    "mj_fwdActuation": 0.001,
    "mj_fullM": 0.002,
}
UNIT = max(WORK_COST.values())  # the largest indivisible unit of work


class VirtualClock:
    """The solver's wall clock replaced by one that advances only by the MuJoCo work done (at
    WORK_COST), so a time-limit test counts work instead of timing a loaded machine: the same
    solve gives the same virtual times on any machine, under any load."""

    def __init__(self):
        self.now = 0.0
        self.reads = 0
        self.calls = 0

    def perf_counter(self):
        self.reads += 1
        return self.now

    monotonic = perf_counter


class _CountingMujoco:
    """The mujoco module, with every call in WORK_COST advancing the clock."""

    def __init__(self, clock):
        self._clock = clock

    def __getattr__(self, name):
        real = getattr(mujoco, name)
        cost = WORK_COST.get(name)
        if cost is None:
            return real

        def counted(*args, **kwargs):
            n = int(args[2]) if name == "mj_step" and len(args) > 2 else 1
            self._clock.now += cost * n
            self._clock.calls += 1
            return real(*args, **kwargs)

        return counted


@pytest.fixture
def virtual_clock(monkeypatch):
    """solve_equilibrium on a VirtualClock (see there)."""
    import tdcr.mujoco._newton as newton_mod
    import tdcr.mujoco.equilibrium as eq_mod

    clock = VirtualClock()
    monkeypatch.setattr(eq_mod, "import_mujoco", lambda: _CountingMujoco(clock))
    monkeypatch.setattr(eq_mod, "time", clock)
    monkeypatch.setattr(newton_mod, "time", clock)
    yield clock
    assert clock.reads > 0 and clock.calls > 0, "the solver no longer reads this clock: the test measured nothing"


@pytest.fixture(autouse=True)
def _tmp_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends warnings to MUJOCO_LOG.TXT in the cwd


def one_segment(disks=10):
    return tdcr.Robot.uniform(1, 0.2, 0.01, disks=disks)


def force(model, data):
    return np.asarray(data.qfrc_actuator) + np.asarray(data.qfrc_passive) - np.asarray(data.qfrc_bias)


def independent_check(chain, res, ctrl, lengths=None, length_tolerance=1e-4):
    """Re-verifies a converged equilibrium with a fresh MjData."""
    model = chain.model
    d = mujoco.MjData(model)
    d.qpos[:] = res.qpos
    d.qvel[:] = 0.0
    d.ctrl[:] = ctrl
    mujoco.mj_forward(model, d)
    f0 = force(model, d)
    assert np.all(np.isfinite(f0))
    assert float(np.max(np.abs(f0))) <= res.tolerance, (np.max(np.abs(f0)), res.tolerance)
    if lengths is not None:
        assert float(np.max(np.abs(np.asarray(d.ten_length) - lengths))) <= length_tolerance
    # stiffness −∂f/∂q on the joint manifold (ball joints: integrate a tangent step)
    nv, h = model.nv, 1e-6
    k = np.zeros((nv, nv))
    for i in range(nv):
        cols = []
        for sign in (1.0, -1.0):
            dq = np.zeros(nv)
            dq[i] = sign * h
            qp = np.array(res.qpos)
            mujoco.mj_integratePos(model, qp, dq, 1.0)
            d.qpos[:] = qp
            mujoco.mj_forward(model, d)
            cols.append(force(model, d))
        k[:, i] = -(cols[0] - cols[1]) / (2 * h)
    eig = np.linalg.eigvalsh(0.5 * (k + k.T))
    assert eig.min() > 0, f"converged at an unstable equilibrium: min eigenvalue {eig.min():.3e}"


# ---------------------------------------------------------------------------------------------
# Unstable actuation
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["simulate", "auto", "newton"])
@pytest.mark.parametrize("tensions", [[300, 300, 300], [300, 0, 300], [1000, 1000, 1000]])
def test_unstable_actuation_every_method(method, tensions):
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = tensions
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([0.0, 0.0]), method=method, time_limit=2.0)
    assert not res.converged
    assert "unstable" in res.reason or "did not" in res.reason or "limit" in res.reason, res.reason
    if "unstable" in res.reason:
        assert res.min_stiffness < 0


def test_gravity_on_a_limp_heavy_chain_is_unstable_not_converged():
    rep = compare(
        one_segment(), tensions=[0, 0, 0], gravity=True, bending_stiffness=1e-6, mjcf_options={"disk_mass": 1.0}
    )
    assert not rep.converged and rep.reason


def test_nan_control_is_not_converged():
    """solve_equilibrium reads data.ctrl as it is: a NaN is MuJoCo's BADCTRL warning."""
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = [math.nan, 0.0, 0.0]
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([1.0, 0.0]), time_limit=2.0)
    assert not res.converged
    assert "mjWARN_BADCTRL" in res.warnings and "mjWARN_BADCTRL" in res.reason


@pytest.mark.parametrize("value", [math.inf, -math.inf, -5.0, 1000.5, 1e300])
def test_out_of_range_controls_are_reported(value):
    """B19 (fixed): ±inf and out-of-ctrlrange controls were clamped by MuJoCo silently (ctrl = -inf
    'converged' at 0 N); now they are not solved: not converged, method 'none', the reason names
    the control and what MuJoCo would have done with it."""
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = [value, 0.0, 0.0]
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([1.0, 0.0]), time_limit=2.0)
    assert not res.converged and res.method == "none", res.reason
    assert "ctrl[0] (actuator_1_1)" in res.reason, res.reason
    assert ("clamp" in res.reason) or ("mjWARN_BADCTRL" in res.reason), res.reason
    assert np.array_equal(chain.data.ctrl, [value, 0.0, 0.0])  # the input is left as it was


def test_controls_at_the_ends_of_ctrlrange_are_solved():
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = [0.0, 0.0, 0.0]
    assert solve_equilibrium(chain.model, chain.data).converged
    chain.data.ctrl[:] = [1000.0, 0.0, 0.0]  # the largest pull: solved (it buckles)
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([1.0, 0.0]), time_limit=2.0)
    assert res.method != "none" and "ctrl" not in res.reason


def test_unlimited_servo_targets_are_not_range_checked():
    """Length servos are not ctrllimited: any finite target (up to mjMAXVAL) is solved."""
    robot = one_segment()
    chain = MujocoChain(robot, actuation="length")
    chain.data.ctrl[:] = robot.tendon_lengths([3.0, 0.4], "base")
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([3.0, 0.4]), time_limit=3.0)
    assert res.method != "none" and res.converged, res.reason


def test_clamping_disabled_skips_the_range_check():
    chain = MujocoChain(one_segment())
    chain.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL)
    chain.data.ctrl[:] = [-0.5, 0.0, 0.0]  # a push MuJoCo applies as given
    res = solve_equilibrium(chain.model, chain.data, chain.qpos_from_q([0.0, 0.0]), time_limit=2.0)
    assert res.method != "none", res.reason


# ---------------------------------------------------------------------------------------------
# Zero stiffness
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["auto", "newton", "simulate"])
def test_zero_stiffness_every_method(method):
    chain = MujocoChain(one_segment(), bending_stiffness=0.0)
    chain.data.ctrl[:] = [1.0, 0.0, 0.0]
    res = solve_equilibrium(chain.model, chain.data, method=method)
    assert not res.converged and res.method == "none"
    assert "stiffness" in res.reason


def test_zero_stiffness_for_length_actuation_and_one_segment_of_two():
    robot = one_segment()
    rep = compare(robot, lengths=robot.tendon_lengths([3.0, 0.4], "base"), bending_stiffness=0.0)
    assert not rep.converged and "stiffness" in rep.reason
    two = tdcr.Robot.uniform(2, 0.2, 0.01, disks=10)
    rep = compare(two, tensions=[1, 0, 0, 0, 1, 0], bending_stiffness=[0.02, 0.0])
    assert not rep.converged and "stiffness" in rep.reason


# ---------------------------------------------------------------------------------------------
# Infeasible length targets
# ---------------------------------------------------------------------------------------------
def kappa_r_above_one(robot):
    seg = robot.segments[0]
    kappa = 1.5 / seg.tendon_radius
    return np.array(
        [seg.length * (1 - seg.tendon_radius * kappa * math.cos(math.pi / 2 - b)) for b in seg.tendon_angles]
    )


@pytest.mark.parametrize("case", ["shrunk_half", "stretched_double", "one_short", "kappa_r_above_one"])
def test_tdcr_infeasible_length_targets_are_not_converged(case):
    robot = one_segment()
    base = robot.tendon_lengths([3.0, 0.4], "base")
    target = {
        "shrunk_half": 0.5 * base,
        "stretched_double": 2.0 * base,
        "one_short": base * np.array([0.8, 1.0, 1.0]),
        "kappa_r_above_one": kappa_r_above_one(robot),
    }[case]
    with pytest.raises(ValueError):
        robot.configuration(target, "base")  # tdcr itself refuses the target
    rep = compare(robot, lengths=target, time_limit=3.0)
    assert not rep.converged
    assert "infeasible" in rep.reason, rep.reason


# ---------------------------------------------------------------------------------------------
# Time limits
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", ["newton", "simulate"])
@pytest.mark.parametrize("limit", [0.01, 0.05])
def test_time_limit_is_honoured_on_a_small_chain(method, limit, virtual_clock):
    """The solve returns within the limit plus one unit of work (virtual time: work counted)."""
    robot = tdcr.Robot.uniform(2, 0.2, 0.01, disks=10)
    chain = MujocoChain(robot)
    chain.data.ctrl[:] = [2, 0, 0, 0, 2, 0]
    kw = dict(max_iter=10**6, jacobian="dense") if method == "newton" else dict(max_steps=10**9, tune_simulation=False)
    res = solve_equilibrium(
        chain.model, chain.data, chain.qpos_from_q([0, 0, 0, 0]), method=method, time_limit=limit, **kw
    )
    assert res.solve_time <= limit + UNIT, res.solve_time
    if not res.converged:
        assert "time limit" in res.reason or "did not converge" in res.reason, res.reason
    else:
        independent_check(chain, res, [2, 0, 0, 0, 2, 0])


def test_a_one_nanosecond_limit_returns_at_once(virtual_clock):
    chain = MujocoChain(tdcr.Robot.uniform(3, 0.2, 0.01, disks=10))
    chain.data.ctrl[:] = np.linspace(0, 2, 9)
    res = solve_equilibrium(chain.model, chain.data, time_limit=1e-9)
    assert res.solve_time <= UNIT, res.solve_time  # at most the first evaluation
    assert res.iterations == 0 and res.simulation_steps == 0
    assert not res.converged and "time limit" in res.reason


@pytest.mark.parametrize("method", ["simulate", "newton", "auto"])
def test_time_limit_holds_on_a_large_chain(method, virtual_clock):
    """B16 (fixed): the limit was checked only between 50-step chunks of the damped simulation
    and between whole finite-difference Jacobians (a 0.05 s limit returned after ~1-3 s on this
    chain); now before every Jacobian column and every step batch sized to the step cost. The
    solve's time is virtual (VirtualClock: MuJoCo work counted at a fixed cost per call, a
    large chain's 20 ms per step), so a loaded machine cannot fail it and a solve that checks
    the limit too rarely fails it on any machine."""
    robot = tdcr.Robot.uniform(6, 0.2, 0.01, disks=40)
    chain = MujocoChain(robot)
    chain.data.ctrl[:] = np.linspace(0, 2, robot.n_tendons)
    kw = {
        "newton": dict(max_iter=10**6, jacobian="dense"),
        "simulate": dict(max_steps=10**9, tune_simulation=False),
        "auto": dict(jacobian="dense"),
    }[method]
    limit = 0.02 if method == "newton" else 0.05
    res = solve_equilibrium(
        chain.model, chain.data, chain.qpos_from_q(np.zeros(12)), method=method, time_limit=limit, **kw
    )
    assert not res.converged
    assert "time limit" in res.reason, res.reason
    assert res.forward_calls + res.simulation_steps > 0  # it did work before the limit
    assert res.solve_time <= limit + UNIT, f"{res.solve_time:.3f} s (virtual) for a {limit} s limit"


# ---------------------------------------------------------------------------------------------
# Never a false convergence
# ---------------------------------------------------------------------------------------------
def tension_cases(rng, n_tendons):
    out = [np.zeros(n_tendons), np.full(n_tendons, 50.0), np.r_[200.0, np.zeros(n_tendons - 1)]]
    out += [rng.uniform(0, 3, n_tendons) for _ in range(8)]
    out += [rng.uniform(0, 1, n_tendons) * rng.choice([1e-6, 10.0, 100.0]) for _ in range(4)]
    return out


@pytest.mark.parametrize("m", [1, 2])
def test_converged_tension_results_are_true_equilibria(m):
    rng = np.random.default_rng(40 + m)
    robot = tdcr.Robot.uniform(m, 0.2, 0.01, disks=8)
    chain = MujocoChain(robot, bending_stiffness=0.02)
    converged = 0
    for u in tension_cases(rng, robot.n_tendons):
        res, _ = chain.solve(tensions=u, time_limit=3.0)
        assert res.reason
        if res.converged:
            converged += 1
            assert res.residual <= res.tolerance and res.min_stiffness > 0 and not res.warnings
            independent_check(chain, res, u)
    assert converged >= 8


@pytest.mark.parametrize("m", [1, 2])
def test_converged_length_results_reach_their_targets(m):
    rng = np.random.default_rng(50 + m)
    robot = tdcr.Robot.uniform(m, 0.2, 0.01, disks=12)
    chain = MujocoChain(robot, actuation="length")
    converged = 0
    for _ in range(8):
        q = np.column_stack([rng.uniform(0, 5, m), rng.uniform(-math.pi, math.pi, m)]).ravel()
        target = robot.tendon_lengths(q, "base") + rng.choice([0.0, 0.0, 2e-3, -2e-3]) * rng.uniform(
            0, 1, robot.n_tendons
        )
        res, _ = chain.solve(lengths=target, time_limit=3.0)
        assert res.reason
        if res.converged:
            converged += 1
            independent_check(chain, res, target, lengths=target)
        else:
            assert "infeasible" in res.reason or "unstable" in res.reason or "limit" in res.reason, res.reason
    assert converged >= 3


# ---------------------------------------------------------------------------------------------
# Bugs of the bridge found by this suite (B17, B18; fixed, now regression tests)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("option", [{"max_iter": -1}, {"max_iter": 0}, {"max_steps": -5}, {"max_steps": 0}])
def test_iteration_limits_are_validated(option):
    """B17 (fixed): max_iter and max_steps must be ≥ 1 (max_iter=-1 made 'auto' skip Newton and
    simulate until the 5 s limit)."""
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = [1.0, 0.0, 0.0]
    with pytest.raises(ValueError) as info:
        solve_equilibrium(chain.model, chain.data, **option)
    assert_names(info.value, next(iter(option)))


@pytest.mark.parametrize("option", ["max_iter", "max_steps"])
@pytest.mark.parametrize("value", [True, 10.0, "10", None, 1j, np.array([10])])
def test_iteration_limits_must_be_integers(option, value):
    chain = MujocoChain(one_segment())
    with pytest.raises(TypeError) as info:
        solve_equilibrium(chain.model, chain.data, **{option: value})
    assert_names(info.value, option)


@pytest.mark.parametrize("option", ["rtol", "atol", "time_limit", "eps", "max_step"])
@pytest.mark.parametrize("value", ["x", None, True, 1j, [1.0], math.nan, math.inf, 0.0, -1.0])
def test_solver_tolerances_are_validated(option, value):
    chain = MujocoChain(one_segment())
    with pytest.raises((TypeError, ValueError)) as info:
        solve_equilibrium(chain.model, chain.data, **{option: value})
    assert_names(info.value, option)


def test_numpy_integer_limits_are_accepted():
    chain = MujocoChain(one_segment())
    chain.data.ctrl[:] = [1.0, 0.0, 0.0]
    res = solve_equilibrium(
        chain.model, chain.data, max_iter=np.int64(50), max_steps=np.int32(1000), time_limit=np.float64(2.0)
    )
    assert res.converged, res.reason


@pytest.mark.parametrize("case", ["soft_chain_under_tension", "tiny_length_target"])
def test_compare_reports_a_failed_recovery_instead_of_raising(case):
    """B18 (fixed): compare() raised ValueError('lengths: infeasible … κR ≥ 1') from its
    continuous-law recovery when the MuJoCo chain curls past κR = 1 (naming 'lengths' even
    for a tension input); now a report, not converged, whose reason names the failed law."""
    robot = one_segment()
    if case == "soft_chain_under_tension":
        rep = compare(robot, tensions=[1, 0, 0], bending_stiffness=1e-12)
        assert "lengths:" not in rep.reason, rep.reason
    else:
        rep = compare(robot, lengths=[1e-300, 0.2, 0.2])
        assert "infeasible" in rep.reason, rep.reason
    assert not rep.converged and rep.reason
    assert "q_continuous is NaN" in rep.reason and "κ·R" in rep.reason, rep.reason
    assert np.all(np.isnan(rep.q_continuous))
    # the disk law (the robot's own, disks=10) still represents the chain: it is compared
    assert rep.refit_law == "disk" and np.all(np.isfinite(rep.q_refit)) and math.isfinite(rep.refit_tip_position_error)


def test_own_law_failure_is_not_compared():
    """A robot without disks is modelled by the continuous law: when that law cannot represent
    the MuJoCo chain the report says so, is not converged, and its tdcr side is NaN."""
    rep = compare(tdcr.Robot.uniform(1, 0.2, 0.01), tensions=[1, 0, 0], bending_stiffness=1e-12, disks_per_segment=10)
    assert not rep.converged and rep.refit_law == "continuous"
    assert "not compared" in rep.reason and "lengths:" not in rep.reason, rep.reason
    assert np.all(np.isnan(rep.q_refit)) and np.all(np.isnan(rep.refit_frames))
    assert math.isnan(rep.refit_tip_position_error) and math.isnan(rep.refit_chain_position_error)
    assert np.all(np.isfinite(rep.disk_frames)) and np.all(np.isfinite(rep.q_disk))


@pytest.mark.parametrize(
    "lengths", [[math.nan, 0.2, 0.2], [0.0, 0.2, 0.2], [-0.1, 0.2, 0.2], [0.2, 0.2], [math.inf, 0.2, 0.2]]
)
def test_bad_length_input_is_refused_up_front(lengths):
    with pytest.raises(ValueError) as info:
        compare(one_segment(), lengths=lengths)
    assert_names(info.value, "lengths")
