"""Run a plan in MuJoCo, with dynamics, gravity and contact: ``execute`` (exported as
:func:`tdcr.mujoco.execute`).

The scene is tdcr's own disk chain of ``plan.robot`` (:func:`tdcr.mjcf.to_mjcf`) with every
obstacle of the plan as a MuJoCo geom (sphere, capsule, box), contact enabled between the
moving disks and the obstacles only, gravity as a base-frame vector, the implicitfast
integrator and a timestep chosen from the stiffness and masses (``_scene.stable_timestep``)
or given. The robot starts at rest in MuJoCo's static equilibrium under the first sample's
controls; the servos then follow the plan sample by sample (linear interpolation in between)
and hold the last sample for ``settle`` seconds.

Actuation (see ``tdcr.mujoco._actuation``): every tendon has a pull-only servo of pull
``clamp(T_ff + kp·(L − L_ref) + kv·L̇, 0, max_tension)``.

* ``"length"``: L_ref the plan's tendon lengths (the disk law of the plan's q for the simulated
  chain), T_ff the ``pretension``, kp = EI/(0.01·ℓ·R²) per tendon (a 1 % quasi-static bend
  error), kv from a damping ratio of 1 (MuJoCo's ``dampratio``).
* ``"tension"``: T_ff from the statics of each sample's shape under the same gravity (the
  pulls balancing its joint moments, refined on the tip with :func:`tdcr.statics.statics`),
  L_ref the tendon lengths statics predicts under T_ff, and a ten times softer kp.

Units are SI: m, s, N, kg, rad.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from .._validate import boolean
from ._actuation import (
    TENSION_FEEDBACK_RATIO,
    balance_tensions,
    ctrl_schedule,
    feedforward_tensions,
    servo_gains,
)
from ._execution_report import ExecutionReport
from ._run import Setup, check_plan, clearance, finish, sample_steps_of, start_at_rest, validate_common
from ._scene import add_obstacles, obstacle_of_geom, stable_timestep
from ._simulate import Probe, simulate
from ._util import _to_physical, import_mujoco
from .mjcf import DEFAULT_BENDING_STIFFNESS, disk_name

__all__ = ["execute"]


def _disk_chain_polyline(frames: np.ndarray, counts: Sequence[int], lengths: Sequence[float]) -> np.ndarray:
    """The backbone polyline (..., 2K − 1, 3) of tdcr's chain: each disk origin, then the joint
    ds/2 along its z axis, then the next disk (``frames`` (..., K, 4, 4))."""
    ds = np.concatenate([[lengths[i] / c] * c for i, c in enumerate(counts)])
    p = frames[..., :, :3, 3]
    z = frames[..., :-1, :3, 2]
    joints = p[..., :-1, :] + 0.5 * ds[:, None] * z
    out = np.empty((*p.shape[:-2], 2 * p.shape[-2] - 1, 3))
    out[..., 0::2, :] = p
    out[..., 1::2, :] = joints
    return out


def _piece_radii(robot: Any, counts: Sequence[int]) -> np.ndarray:
    """Outer radius (m, 0 where unset) of each polyline piece (two per disk)."""
    return np.concatenate(
        [[s.radius if s.radius is not None else 0.0] * (2 * counts[i]) for i, s in enumerate(robot.segments)]
    )


def _build(mj: Any, chain: Any, obstacles: Sequence[Any], kp: np.ndarray, timestep: Optional[float], q0: Any) -> Any:
    """The MJCF of the scene: the chain with its servos' gains and the obstacles, the timestep
    chosen at the start pose when not given. Returns (xml, omega_max)."""
    spec = mj.MjSpec.from_string(chain.xml)
    for a, k in zip(spec.actuators, kp):
        lo, hi = list(a.forcerange)
        a.set_to_position(kp=float(k), dampratio=1.0)
        a.forcelimited, a.forcerange = True, [lo, hi]
    geoms = [f"{disk_name(i + 1, k)}_geom" for i, n in enumerate(chain.disks_per_segment) for k in range(1, n + 1)]
    add_obstacles(mj, spec, obstacles, np.eye(4), geoms)
    model = spec.compile()
    data = mj.MjData(model)
    data.qpos[:] = chain.qpos_from_q(q0)
    mj.mj_forward(model, data)
    dt, omega = stable_timestep(mj, model, data)
    spec.option.timestep = float(timestep) if timestep is not None else dt
    return spec.to_xml(), omega


def execute(
    plan: Any,
    *,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
    disk_mass: Union[float, Sequence[float]] = 1e-3,
    gravity: Optional[Sequence[float]] = None,
    actuation: str = "length",
    settle: float = 1.0,
    timestep: Optional[float] = None,
    tracking_tolerance: Optional[float] = None,
    pretension: Optional[float] = None,
    max_tension: float = 1000.0,
    progress: bool = False,
    **mjcf_options: Any,
) -> ExecutionReport:
    """Runs ``plan`` (from :func:`tdcr.plan_dcm`) on a MuJoCo disk chain of ``plan.robot``.

    The scene: the disk chain of :func:`tdcr.mjcf.to_mjcf` with the plan's obstacles as geoms,
    contact between the moving disks and the obstacles only, implicitfast at a stable timestep,
    starting at rest in the static equilibrium of the first sample. The two actuation modes and
    the choice of kp and kv are described in the guide "Running a plan in MuJoCo"
    (docs/execute.md).

    Args:
        plan: a :class:`tdcr.Plan`; its ``t`` gives the timing (scale it to run slower).
        disks_per_segment: disks per segment (int or one per segment); ``None``: each
            segment's ``disks``, else 10.
        bending_stiffness: EI per segment (N·m², > 0).
        disk_mass: mass of each moving disk (kg, > 0; scalar, per segment or per disk).
        gravity: (3,) gravitational acceleration in the base frame (m/s², finite); ``None``: none.
        actuation: ``"length"`` or ``"tension"``.
        settle: how long the last sample's controls are held at the end (s, ≥ 0).
        timestep: MuJoCo timestep (s, > 0); ``None``: half the explicit-stability limit of
            the highest natural frequency at the start pose, at most 1 ms.
        tracking_tolerance: largest tip deviation allowed at a sample (m, > 0); ``None``: the
            plan's ``tracking_tolerance``.
        pretension: smallest feed-forward pull of every tendon (N, ≥ 0; ``None``: 1 N). In
            ``"length"`` mode the targets are shortened by pretension/kp.
        max_tension: the servos' largest pull (N, > 0); a tendon reaching it is saturated.
        progress: show a tqdm progress bar over the samples.
        **mjcf_options: further options of :func:`tdcr.mjcf.to_mjcf` (e.g. ``disk_radius``,
            ``damping``, ``armature``); not ``actuation``, ``gravity``, ``kp``, ``timestep``.

    Returns:
        A frozen :class:`ExecutionReport`.

    Raises:
        TypeError, ValueError: naming the argument, for a bad plan or option (a negative
            ``timestep`` or ``settle``, an unknown ``actuation``, a non-finite ``gravity``).
    """
    wall0 = time.perf_counter()
    mj = import_mujoco()
    from .chain import MujocoChain

    check_plan(plan)
    opts = validate_common(actuation, gravity, settle, timestep, tracking_tolerance, pretension, max_tension, plan)
    progress = boolean("progress", progress)
    for bad in ("actuation", "gravity", "kp", "timestep", "max_tension", "integrator"):
        if bad in mjcf_options:
            raise TypeError(f"mjcf_options: {bad!r} is set by execute itself; pass it as execute's own argument")
    robot = plan.robot
    chain = MujocoChain(
        robot, disks_per_segment, bending_stiffness, "length", list(opts.gravity), disk_mass=disk_mass,
        max_tension=opts.max_tension, integrator="implicitfast", **mjcf_options,
    )  # fmt: skip
    q = np.asarray(plan.q_kappa_phi(), dtype=np.float64)
    qp = np.stack([_to_physical(x, robot.convention) for x in q])
    kp = servo_gains(robot, chain.bending_stiffness)
    if opts.actuation == "tension":
        kp = TENSION_FEEDBACK_RATIO * kp
    xml, omega = _build(mj, chain, plan.obstacles, kp, opts.timestep, q[0])
    model = mj.MjModel.from_xml_string(xml)
    data = mj.MjData(model)
    dt = float(model.opt.timestep)
    planned_tips = np.asarray(robot.forward(q))[:, -1, :3, 3]
    qpos = np.stack([chain.qpos_from_q(x) for x in q])
    pre = 1.0 if opts.pretension is None else opts.pretension
    opts = dataclasses.replace(opts, pretension=pre)
    l_ref, t_ff, needed = _references(mj, chain, model, data, qpos, qp, planned_tips, opts)
    ctrl_samples = l_ref - t_ff / kp
    steps = sample_steps_of(plan.t, dt)
    n_steps = int(steps[-1]) + round(opts.settle / dt)
    ctrl = ctrl_schedule(plan.t, n_steps, dt, ctrl_samples)
    eq, initial_qpos, initial_qvel = start_at_rest(mj, model, data, ctrl_samples[0], qpos[0])
    counts = chain.disks_per_segment
    seg_lengths = [s.length for s in robot.segments]
    radii = _piece_radii(robot, counts)

    def polyline(f: np.ndarray) -> np.ndarray:
        return _disk_chain_polyline(f, counts, seg_lengths)

    bodies = np.asarray(chain.model_map.disk_bodies, dtype=np.int64)
    probe = Probe(
        tendon_ids=np.arange(model.ntendon),
        actuator_ids=np.arange(model.nu),
        gears=np.asarray(model.actuator_gear[:, 0], dtype=np.float64),
        obstacle_of_geom=obstacle_of_geom(mj, model, len(plan.obstacles)),
        body_names=tuple(mj.mj_id2name(model, mj.mjtObj.mjOBJ_BODY, b) or f"body {b}" for b in range(model.nbody)),
        reach=float(robot.total_length),
        bodies=bodies,
        offsets=np.broadcast_to(np.eye(4), (len(bodies), 4, 4)),
        base=np.eye(4),
        clearance=(lambda f: clearance(polyline(f), radii, plan.obstacles)) if plan.obstacles else None,
    )
    run = simulate(mj, model, data, ctrl, steps, probe, progress=progress)
    return finish(
        Setup(
            plan=plan,
            actuation=opts.actuation,
            opts=opts,
            xml=xml,
            omega=omega,
            initial_qpos=initial_qpos,
            initial_qvel=initial_qvel,
            ctrl=ctrl,
            sample_steps=steps,
            timestep=dt,
            planned_tips=planned_tips,
            target_lengths=l_ref,
            feedforward=t_ff,
            needed=needed,
            kp=np.asarray(model.actuator_gainprm[:, 0], dtype=np.float64),
            kv=-np.asarray(model.actuator_biasprm[:, 2], dtype=np.float64),
            equilibrium=eq,
            polyline=polyline,
            piece_radii=radii,
            tendon_label=lambda j: f"tendon {j} ({mj.mj_id2name(model, mj.mjtObj.mjOBJ_TENDON, j)})",
            wall0=wall0,
            probe=probe,
        ),
        run,
    )


def _references(
    mj: Any, chain: Any, model: Any, data: Any, qpos: np.ndarray, qp: np.ndarray, tips: np.ndarray, opts: Any
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(L_ref, T_ff, needed) per sample and tendon: the servo references (m), the feed-forward
    pulls (N) and where the plan needs a tendon's pull (slack there is a failure)."""
    if opts.actuation == "length":
        l_ref = np.asarray(chain.model_map.robot.tendon_lengths(qp, reference="base"), dtype=np.float64)
        needed = balance_tensions(mj, model, data, qpos, 0.0) > 0.0
        return l_ref, np.full_like(l_ref, opts.pretension), needed
    options = _statics_options(chain, opts.gravity)
    t_ff, l_ref, _ = feedforward_tensions(
        mj, model, data, qpos, tips, chain.model_map.robot, options, opts.pretension, opts.max_tension
    )
    return l_ref, t_ff, np.ones_like(t_ff, dtype=bool)


def _statics_options(chain: Any, gravity: Sequence[float]) -> Optional[dict]:
    """The options of :func:`tdcr.statics.statics` for the chain MuJoCo simulates, read from its
    model as for any imported model (:func:`~tdcr.mujoco.prediction.external_statics_options`:
    its joints, torsion hinges included, its disk masses and gravity), or None where statics
    cannot model it (the feed-forward is then the least-squares balance alone)."""
    from .prediction import external_statics_options

    options, why = external_statics_options(chain.model_map)
    if why and any(gravity):
        raise ValueError(f"disk_mass: actuation='tension' under gravity needs a chain statics models ({why})")
    return None if why else options
