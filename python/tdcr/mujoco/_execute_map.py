""":meth:`tdcr.mujoco.MujocoModelMap.execute`: a plan made on ``map.robot`` run on the imported
MuJoCo model with its own actuators.

* A ``<position>``-like actuator (fixed gain, affine bias) on a tendon gets that tendon's length
  at the planned shape (MuJoCo's own ``ten_length`` at :meth:`MujocoModelMap.qpos_from_q` of
  the sample), times its gear: ``ctrl`` is in actuator-length units.
* A motor gets the feed-forward pull of the tendon, ``ctrl = tension / sign`` with the map's
  ``actuator_signs``: the non-negative pulls ≥ ``pretension`` balancing the joint moments of the
  planned shape in MuJoCo's model (least squares), refined on the tip by
  :func:`tdcr.statics.statics` where statics models the model
  (:func:`~tdcr.mujoco.prediction.external_statics_options`). Motors get no feedback.

Refused (ValueError saying why): a tendon without an actuator or with another kind of
actuator, and a motor whose ``ctrlrange`` cannot give the pulls the plan needs.
Obstacles are added to a copy of the model (``MjSpec``), in the base plane's frame.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Optional, Sequence

import numpy as np

from .._validate import boolean
from ._actuation import balance_tensions, ctrl_schedule, feedforward_tensions
from ._run import Setup, check_plan, clearance, finish, same_robot, sample_steps_of, start_at_rest, validate_common
from ._scene import add_obstacles, obstacle_of_geom, stable_timestep
from ._simulate import Probe, simulate
from ._util import _to_physical, import_mujoco

__all__ = ["execute_map"]


def _check_actuators(mp: Any) -> None:
    for k, kind in enumerate(mp.actuator_kinds):
        if kind not in ("motor", "position"):
            what = "no actuator" if kind == "none" else "an actuator that is neither a motor nor a position servo"
            raise ValueError(
                f"model: tdcr tendon {k} (MuJoCo tendon {mp.tendon_ids[k]}) has {what}, so the plan cannot be "
                f"realised on it"
            )


def _check_motor_range(mj: Any, mp: Any, model: Any, ctrl: np.ndarray) -> None:
    """ValueError when a motor's ctrlrange cannot give the controls the plan needs."""
    for k, a in enumerate(mp.actuator_ids):
        if mp.actuator_kinds[k] != "motor" or not bool(model.actuator_ctrllimited[a]):
            continue
        lo, hi = (float(x) for x in model.actuator_ctrlrange[a])
        need_lo, need_hi = float(ctrl[:, a].min()), float(ctrl[:, a].max())
        if need_lo < lo - 1e-12 or need_hi > hi + 1e-12:
            raise ValueError(
                f"model: the motor of tdcr tendon {k} (actuator {a}) has ctrlrange [{lo:g}, {hi:g}], but the plan "
                f"needs controls in [{need_lo:g}, {need_hi:g}] (pulls up to "
                f"{max(abs(need_lo), abs(need_hi)) * abs(mp.actuator_signs[k]):.4g} N)"
            )


def execute_map(
    mp: Any,
    plan: Any,
    *,
    gravity: Optional[Sequence[float]] = None,
    settle: float = 1.0,
    timestep: Optional[float] = None,
    tracking_tolerance: Optional[float] = None,
    pretension: Optional[float] = None,
    progress: bool = False,
    source: Any = None,
) -> Any:
    """See :meth:`tdcr.mujoco.MujocoModelMap.execute`."""
    wall0 = time.perf_counter()
    mj = import_mujoco()
    check_plan(plan)
    why = same_robot(plan.robot, mp.robot)
    if why is not None:
        raise ValueError(f"plan: made on another robot than map.robot ({why}); plan on map.robot")
    kinds = set(mp.actuator_kinds)
    actuation = "tension" if kinds == {"motor"} else "length" if kinds == {"position"} else "mixed"
    opts = validate_common("length", gravity, settle, timestep, tracking_tolerance, pretension, 1e300, plan)
    progress = boolean("progress", progress)
    pre = 1.0 if opts.pretension is None else opts.pretension
    _check_actuators(mp)
    base = np.asarray(mp.base_frame)
    spec = _spec_of(mj, mp.model, source)
    geoms = [
        mj.mj_id2name(mp.model, mj.mjtObj.mjOBJ_GEOM, g)
        for g in range(mp.model.ngeom)
        if int(mp.model.geom_bodyid[g]) in set(mp.disk_bodies[1:])
    ]
    if plan.obstacles and not all(geoms):
        spec, geoms = _name_geoms(mj, spec, mp)
    add_obstacles(mj, spec, plan.obstacles, base, geoms)
    if gravity is not None:
        spec.option.gravity = base[:3, :3] @ np.asarray(opts.gravity)
    q = np.asarray(plan.q_kappa_phi(), dtype=np.float64)
    qpos = np.stack([mp.qpos_from_q(_to_physical(x, plan.robot.convention)) for x in q])
    model = spec.compile()
    data = mj.MjData(model)
    data.qpos[:] = qpos[0]
    mj.mj_forward(model, data)
    dt_stable, omega = stable_timestep(mj, model, data)
    spec.option.timestep = opts.timestep if opts.timestep is not None else min(dt_stable, float(mp.model.opt.timestep))
    xml = spec.to_xml()
    model = mj.MjModel.from_xml_string(xml)
    data = mj.MjData(model)
    dt = float(model.opt.timestep)
    planned_tips = np.asarray(plan.robot.forward(q))[:, -1, :3, 3]
    tids = np.asarray(mp.tendon_ids)
    t_ff, l_ref, _ = feedforward_tensions(
        mj, model, data, qpos, planned_tips, plan.robot, None, pre, 1e300, tendon_ids=tids
    )
    ctrl_samples = np.zeros((len(q), model.nu))
    acts = np.asarray(mp.actuator_ids)
    gear = np.asarray(model.actuator_gear[acts, 0], dtype=np.float64)
    signs = np.asarray(mp.actuator_signs)
    is_motor = np.array([k == "motor" for k in mp.actuator_kinds])
    ctrl_samples[:, acts] = np.where(is_motor, t_ff / np.where(is_motor, signs, 1.0), gear * l_ref)
    _check_motor_range(mj, mp, model, ctrl_samples)
    needed = is_motor | (balance_tensions(mj, model, data, qpos, 0.0)[:, tids] > 0.0)
    steps = sample_steps_of(plan.t, dt)
    n_steps = int(steps[-1]) + round(opts.settle / dt)
    ctrl = ctrl_schedule(plan.t, n_steps, dt, ctrl_samples)
    eq, initial_qpos, initial_qvel = start_at_rest(mj, model, data, ctrl_samples[0], qpos[0])
    opts = dataclasses.replace(opts, pretension=pre)

    radii = np.array([s.radius or 0.0 for s in plan.robot.segments for _ in range(s.disks)], dtype=np.float64)
    probe = Probe(
        tendon_ids=tids,
        actuator_ids=acts,
        gears=gear,
        obstacle_of_geom=obstacle_of_geom(mj, model, len(plan.obstacles)),
        body_names=tuple(mj.mj_id2name(model, mj.mjtObj.mjOBJ_BODY, b) or f"body {b}" for b in range(model.nbody)),
        reach=float(plan.robot.total_length),
        bodies=np.asarray(mp.disk_bodies, dtype=np.int64),
        offsets=np.asarray(mp.plane_offsets, dtype=np.float64),
        base=base,
        clearance=(lambda f: clearance(f[..., :, :3, 3], radii, plan.obstacles)) if plan.obstacles else None,
    )
    run = simulate(mj, model, data, ctrl, steps, probe, progress=progress)
    kp = np.where(is_motor, np.nan, np.asarray(model.actuator_gainprm[acts, 0], dtype=np.float64))
    kv = np.where(is_motor, np.nan, -np.asarray(model.actuator_biasprm[acts, 2], dtype=np.float64))
    return finish(
        Setup(
            plan=plan,
            actuation=actuation,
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
            feedforward=np.where(is_motor, t_ff, np.nan),
            needed=needed,
            kp=kp,
            kv=kv,
            equilibrium=eq,
            polyline=lambda f: f[..., :, :3, 3],
            piece_radii=radii,
            tendon_label=lambda j: f"tdcr tendon {j} (MuJoCo tendon {mp.tendon_ids[j]})",
            wall0=wall0,
            probe=probe,
        ),
        run,
    )


def _spec_of(mj: Any, model: Any, source: Any) -> Any:
    """A fresh ``MjSpec`` of the model: from ``source`` (MJCF text or an ``MjSpec``, copied), or,
    when None, from MuJoCo's last loaded XML (``mj_saveLastXML``). Either must compile to a model
    of the same sizes and ``qpos0`` as ``model``, else ValueError asks for ``source=``."""
    import os
    import tempfile

    if source is None:
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "model.xml")
            try:
                mj.mj_saveLastXML(path, model)
                with open(path, encoding="utf-8") as fh:
                    spec = mj.MjSpec.from_string(fh.read())
            except Exception as exc:
                raise ValueError(f"source: the model's MJCF is not available ({exc}); pass source=") from None
    elif isinstance(source, str):
        spec = mj.MjSpec.from_string(source)
    elif isinstance(source, mj.MjSpec):
        spec = source.copy()
    else:
        raise TypeError(f"source: expected MJCF text, a mujoco.MjSpec or None, got {type(source).__name__}")
    try:
        check = spec.copy().compile()
    except Exception as exc:
        raise ValueError(f"source: does not compile ({exc})") from None
    sizes = ("nq", "nv", "nbody", "ngeom", "ntendon", "nu", "nsite")
    if any(getattr(check, n) != getattr(model, n) for n in sizes) or not np.allclose(check.qpos0, model.qpos0):
        raise ValueError(
            "source: is not the MJCF of map.model (its sizes or qpos0 differ); pass the model's own MJCF as source="
        )
    return spec


def _name_geoms(mj: Any, spec: Any, mp: Any) -> Any:
    """Names the unnamed geoms of the chain bodies (``chain_geom_{id}``) so that contact bits
    can be set on them; returns (spec, names)."""
    names = []
    chain = set(mp.disk_bodies[1:])
    for g, geom in enumerate(spec.geoms):
        if int(mp.model.geom_bodyid[g]) in chain:
            if not geom.name:
                geom.name = f"chain_geom_{g}"
            names.append(geom.name)
    return spec, names
