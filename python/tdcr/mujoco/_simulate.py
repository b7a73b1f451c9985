"""The stepping loop of :func:`tdcr.mujoco.execute`: plain ``mj_step`` with one precomputed
control row per step, a measurement at every plan sample, contact events as they happen, and
at every step the end disk's pose, the actuator forces and (with obstacles) the smallest
clearance of the backbone, so that the verdict covers the whole run.

The Python work per MuJoCo step is one row copy into ``data.ctrl``, the ``mj_step`` call, a
check of ``data.ncon`` and two or three row copies out of ``data`` (after ``mj_step`` its
kinematics and actuator forces are those of the state the step started from, at
``i·timestep``). The chain's body poses are buffered in chunks of ``CHUNK`` steps, and each
chunk's clearance is computed in one batched call, so memory stays bounded by the chunk.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ._tensions import pulls

__all__ = ["CHUNK", "ContactEvent", "Probe", "Run", "Steps", "frames_of", "simulate"]

#: A state is called blown up when a joint speed exceeds this (rad/s or m/s).
MAX_SPEED = 1e4

#: Steps whose chain poses are buffered before their clearance is computed in one call.
CHUNK = 1024


@dataclass(frozen=True)
class ContactEvent:
    """One contact between an obstacle and a body of the robot, over consecutive MuJoCo steps.

    Attributes:
        time: time of the first step in contact (s, from the plan's first sample).
        end_time: time of the last step in contact (s).
        obstacle: index into the plan's ``obstacles``.
        body: name of the robot body touching it (e.g. ``"disk_2_3"``).
        depth: largest penetration depth over the event (m, > 0).
        normal_force: largest normal contact force over the event (N).
        steps: number of MuJoCo steps in contact.
    """

    time: float
    end_time: float
    obstacle: int
    body: str
    depth: float
    normal_force: float
    steps: int


@dataclass(frozen=True)
class Probe:
    """What is read: ``bodies`` (K,), the MuJoCo ids of the disk bodies (base first), whose world
    poses times ``offsets`` (K, 4, 4) and seen from ``base`` (4, 4, the world pose of the
    report's base frame) are the disk frames (:func:`frames_of`); at every sample all of them,
    the tendons ``tendon_ids`` (tdcr order) and the actuator of each tendon with its gear; at
    every step the end disk's, and all of them when ``clearance`` is set: it maps a chunk of
    disk frames (c, K, 4, 4) to the clearance (c, n_obstacles) (m)."""

    tendon_ids: np.ndarray
    actuator_ids: np.ndarray
    gears: np.ndarray
    obstacle_of_geom: np.ndarray
    body_names: Tuple[str, ...]
    reach: float
    bodies: np.ndarray
    offsets: np.ndarray
    base: np.ndarray
    clearance: Optional[Callable[[np.ndarray], np.ndarray]] = None


def frames_of(probe: Probe, xpos: np.ndarray, xmat: np.ndarray, which: Any) -> np.ndarray:
    """Disk frames (..., k, 4, 4) in the base frame from world body positions (..., k, 3) and
    row-major rotations (..., k, 9) of the disks ``which`` (an index into ``probe.bodies``)."""
    t = np.zeros((*xpos.shape[:-1], 4, 4))
    t[..., :3, :3] = xmat.reshape(*xmat.shape[:-1], 3, 3)
    t[..., :3, 3] = xpos
    t[..., 3, 3] = 1.0
    return np.linalg.inv(probe.base) @ (t @ probe.offsets[which])


@dataclass(frozen=True)
class Steps:
    """What :func:`simulate` read at every MuJoCo step i (row i: the state at ``i·timestep``,
    under the control ``ctrl[i]``; NaN after an instability): the end disk's world position
    (n_steps, 3) and rotation (n_steps, 9), the actuator forces (n_steps, nu), and with
    obstacles the smallest clearance (n_steps,) (m; +inf without) and its obstacle (−1
    without)."""

    tip_xpos: np.ndarray
    tip_xmat: np.ndarray
    actuator_force: np.ndarray
    clearance: np.ndarray
    obstacle: np.ndarray


@dataclass(frozen=True)
class Run:
    """Raw results of :func:`simulate` (NaN after an instability)."""

    frames: np.ndarray
    tendon_lengths: np.ndarray
    tensions: np.ndarray
    final_frames: np.ndarray
    final_tensions: np.ndarray
    contacts: Tuple[ContactEvent, ...]
    unstable: Optional[Tuple[float, str]]
    loop_time: float
    steps_done: int
    steps: Steps


class _Contacts:
    """Open and closed contact events, keyed by (obstacle, body)."""

    def __init__(self, mj: Any, model: Any, probe: Probe) -> None:
        self.mj, self.model, self.probe = mj, model, probe
        self.open: Dict[Tuple[int, int], List[Any]] = {}
        self.done: List[ContactEvent] = []
        self.f6 = np.zeros(6)

    def record(self, data: Any, step: int, dt: float) -> None:
        og = self.probe.obstacle_of_geom
        for i in range(data.ncon):
            c = data.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            o, g = (og[g1], g2) if og[g1] >= 0 else (og[g2], g1)
            if o < 0:
                continue
            self.mj.mj_contactForce(self.model, data, i, self.f6)
            key = (int(o), int(self.model.geom_bodyid[g]))
            ev = self.open.get(key)
            if ev is None or ev[1] != step - 1:
                if ev is not None:
                    self._close(key, ev, dt)
                ev = self.open[key] = [step, step, 0.0, 0.0, 0]
            ev[1], ev[4] = step, ev[4] + 1
            ev[2] = max(ev[2], -float(c.dist))
            ev[3] = max(ev[3], abs(float(self.f6[0])))

    def _close(self, key: Tuple[int, int], ev: List[Any], dt: float) -> None:
        self.done.append(
            ContactEvent(
                time=ev[0] * dt,
                end_time=ev[1] * dt,
                obstacle=key[0],
                body=self.probe.body_names[key[1]],
                depth=ev[2],
                normal_force=ev[3],
                steps=ev[4],
            )
        )

    def events(self, dt: float) -> Tuple[ContactEvent, ...]:
        for key, ev in self.open.items():
            self._close(key, ev, dt)
        self.open = {}
        return tuple(sorted(self.done, key=lambda e: (e.time, e.obstacle, e.body)))


def _measure(mj: Any, model: Any, data: Any, probe: Probe) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    mj.mj_forward(model, data)
    lengths = np.asarray(data.ten_length)[probe.tendon_ids]
    tensions = pulls(probe.gears, np.asarray(data.actuator_force)[probe.actuator_ids])
    b = probe.bodies
    frames = frames_of(probe, np.asarray(data.xpos)[b], np.asarray(data.xmat)[b], slice(None))
    return frames, lengths, tensions


def _instability(mj: Any, model: Any, data: Any, probe: Probe, frames: np.ndarray, warn0: int) -> Optional[str]:
    """Why the state is not a usable simulation, or None."""
    if int(data.warning[int(mj.mjtWarning.mjWARN_BADQACC)].number) > warn0:
        return "MuJoCo raised mjWARN_BADQACC (NaN or huge accelerations) and reset the state"
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)) and np.all(np.isfinite(frames))):
        return "the state is not finite (NaN or inf)"
    v = float(np.max(np.abs(data.qvel), initial=0.0))
    if v > MAX_SPEED:
        return f"a joint speed of {v:.3g} (rad/s) exceeds {MAX_SPEED:g}: the simulation blew up"
    r = float(np.max(np.linalg.norm(frames[:, :3, 3], axis=1)))
    if r > 1.5 * probe.reach:
        return f"a disk is {r:.3g} m from the base, beyond 1.5 × the robot's length: the simulation blew up"
    return None


class _ChainChunks:
    """The disk bodies' world poses of up to ``CHUNK`` steps, and the smallest clearance of
    each step once its chunk is full (or the run ends)."""

    def __init__(self, probe: Probe, n_steps: int) -> None:
        b = np.asarray(probe.bodies, dtype=np.int64)
        contiguous = len(b) > 0 and np.array_equal(b, np.arange(b[0], b[0] + len(b)))
        self.sel: Any = slice(int(b[0]), int(b[-1]) + 1) if contiguous else b
        self.probe = probe
        rows = CHUNK if probe.clearance is not None else 0
        self.pos = np.empty((rows, len(b), 3))
        self.mat = np.empty((rows, len(b), 9))
        self.clearance = np.full(n_steps, np.inf)
        self.obstacle = np.full(n_steps, -1, dtype=np.int64)

    def flush(self, first: int, n: int) -> None:
        """Clearance of steps first … first + n − 1 (the chunk's rows 0 … n − 1)."""
        if n <= 0 or self.probe.clearance is None:
            return
        frames = frames_of(self.probe, self.pos[:n], self.mat[:n], slice(None))
        cl = self.probe.clearance(frames)
        cl = np.where(np.isnan(cl), -np.inf, cl)
        self.obstacle[first : first + n] = np.argmin(cl, axis=1)
        self.clearance[first : first + n] = np.min(cl, axis=1)


def simulate(
    mj: Any,
    model: Any,
    data: Any,
    ctrl: np.ndarray,
    sample_steps: np.ndarray,
    probe: Probe,
    progress: bool = False,
) -> Run:
    """Steps ``data`` through every row of ``ctrl`` and measures it at ``sample_steps``
    (sample 0 is the initial state, measured before stepping) and at every step (:class:`Steps`)."""
    dt = float(model.opt.timestep)
    n_s, n_steps = len(sample_steps), len(ctrl)
    k_disks = len(probe.bodies)
    nt = len(probe.tendon_ids)
    frames = np.full((n_s, k_disks, 4, 4), np.nan)
    lengths = np.full((n_s, nt), np.nan)
    tensions = np.full((n_s, nt), np.nan)
    tip_p = np.full((n_steps, 3), np.nan)
    tip_r = np.full((n_steps, 9), np.nan)
    force = np.full((n_steps, model.nu), np.nan)
    chunks = _ChainChunks(probe, n_steps)
    chain = probe.clearance is not None
    tip = int(probe.bodies[-1])
    xpos, xmat, act = data.xpos, data.xmat, data.actuator_force
    contacts = _Contacts(mj, model, probe)
    warn0 = int(data.warning[int(mj.mjtWarning.mjWARN_BADQACC)].number)
    frames[0], lengths[0], tensions[0] = _measure(mj, model, data, probe)
    bounds = [*list(np.asarray(sample_steps, dtype=np.int64)), n_steps]
    bar = _progress_bar(progress, n_s)
    step, u = mj.mj_step, data.ctrl
    cpos, cmat, sel = chunks.pos, chunks.mat, chunks.sel
    unstable: Optional[Tuple[float, str]] = None
    t0 = time.perf_counter()
    i = 0
    for k in range(1, len(bounds)):
        for i in range(bounds[k - 1], bounds[k]):
            u[:] = ctrl[i]
            step(model, data)
            # after mj_step: the kinematics and forces of the state at i·dt
            tip_p[i] = xpos[tip]
            tip_r[i] = xmat[tip]
            force[i] = act
            if chain:
                j = i % CHUNK
                cpos[j] = xpos[sel]
                cmat[j] = xmat[sel]
                if j == CHUNK - 1:
                    chunks.flush(i - j, CHUNK)
            if data.ncon:
                contacts.record(data, i, dt)
        f, ln, tn = _measure(mj, model, data, probe)
        why = _instability(mj, model, data, probe, f, warn0)
        if why is not None:
            unstable = (bounds[k] * dt, why)
            break
        if k < n_s:
            frames[k], lengths[k], tensions[k] = f, ln, tn
        else:
            final = (f, tn)
        if bar is not None:
            bar.update(1)
    loop_time = time.perf_counter() - t0
    if chain and n_steps and (i + 1) % CHUNK:  # a full last chunk was flushed in the loop
        chunks.flush(i - i % CHUNK, i % CHUNK + 1)
    if bar is not None:
        bar.close()
    if unstable is not None:
        final = (np.full_like(frames[0], np.nan), np.full(nt, np.nan))
        # the interval that blew up is not a measurement
        lo = bounds[k - 1]
        tip_p[lo:], tip_r[lo:], force[lo:] = np.nan, np.nan, np.nan
        chunks.clearance[lo:], chunks.obstacle[lo:] = np.nan, -1
    return Run(
        frames=frames,
        tendon_lengths=lengths,
        tensions=tensions,
        final_frames=final[0],
        final_tensions=final[1],
        contacts=contacts.events(dt),
        unstable=unstable,
        loop_time=loop_time,
        steps_done=i + 1 if n_steps else 0,
        steps=Steps(
            tip_xpos=tip_p,
            tip_xmat=tip_r,
            actuator_force=force,
            clearance=chunks.clearance,
            obstacle=chunks.obstacle,
        ),
    )


def _progress_bar(progress: bool, total: int) -> Any:
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError as exc:  # pragma: no cover - tqdm is in the plot and test extras
        raise ImportError("progress=True needs tqdm: pip install 'tdcr[plot]'") from exc
    return tqdm(total=total, desc="executing", unit="sample")
