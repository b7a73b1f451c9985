"""MuJoCo MJCF export of a tendon-driven continuum robot as a disk chain.

This module writes XML text only. It does **not** import :mod:`mujoco`; compile the result with
``mujoco.MjModel.from_xml_string(xml)`` (the ``tdcr[mujoco]`` extra) or use
:mod:`tdcr.mujoco`, which also solves the static equilibrium.

Model (ERRATA E7, the chain of :meth:`tdcr.Robot.disk_frames`)
--------------------------------------------------------------
* Segment ``i`` (1-based) of length ℓ_i carries ``n_i`` disks at spacing ``ds = ℓ_i / n_i``.
  Disk 0 (``disk_0_0``) is the base disk, fixed to the world at the origin with identity
  orientation (the robot's base frame). Disk ``k`` of segment ``i`` is a child body of the
  previous disk, ``ds`` further along the parent's z axis.
* Every moving disk has a ``ball`` joint halfway between it and its parent (at ``z = -ds/2`` in
  its own frame): half-link ``ds/2``, rotation, half-link ``ds/2``. Its stiffness is
  ``EI/ds`` N·m/rad, isotropic (bending and torsion alike), so that a moment M bends the chain
  by δ = M·ds/EI per joint, i.e. κ = M/EI. With ``torsion_stiffness=GJ`` the ball joint is
  replaced by three hinges at the same point, about x and y (``EI/ds``) then z (``GJ/ds``),
  named ``joint_{i}_{k}_x``, ``_y``, ``_z``. With the bend δ = κ·ds about (−sin φ, cos φ, 0), the
  chain is exactly ``robot.disk_frames(q)`` (torsion-free, physical disk frames).
* Tendon ``j`` (1-based, in ``tendon_angles`` order) of segment ``i`` has a hole, a site at
  ``(R_i cos β_ij, R_i sin β_ij, 0)``, on the base disk and on every disk of segments 1…i. Its
  ``<spatial>`` tendon runs through these sites from the base disk to the end disk of segment
  ``i``. Each straight chord spans exactly one ball joint; its length obeys the disk law
  ``ds·cos(δ/2) − 2R·sin(δ/2)·cos(β − φ)`` (E7).
* Actuation ``"tension"``: a ``<motor>`` per tendon with ``gear = -1``, so ``ctrl`` is the pull
  in N (``ctrlrange = [0, max_tension]``, pull-only). ``"length"``: a ``<position>`` servo per
  tendon, ``ctrl`` is the target tendon length (m, base-referenced), force
  ``kp·(ctrl − length)`` limited to ``[-max_tension, 0]`` (pull-only: a slack tendon pushes
  nothing). A servo settles ``|force|/kp`` longer than its target.
* Contacts are disabled (``<flag contact="disable"/>`` and ``contype = conaffinity = 0``);
  gravity is ``0 0 -9.81`` when ``gravity=True``, a given 3-vector (m/s², base frame), else zero.
  The base disk faces +z.
* Size: a model of more than ``MAX_BODIES`` (100 000) bodies is refused (``disks_per_segment``) before
  any text is written.

Names (stable; use the helpers below rather than formatting them yourself)
--------------------------------------------------------------------------
=================  ==========================  =============================================
element            name                        meaning
=================  ==========================  =============================================
body               ``disk_0_0``                base disk (fixed)
body               ``disk_{i}_{k}``            disk k = 1…n_i of segment i = 1…m
joint (ball)       ``joint_{i}_{k}``           joint between disk k−1 (or the previous
                                               segment's end disk) and disk k of segment i
site               ``hole_{i}_{j}_{s}_{k}``    hole of tendon j of segment i on disk (s, k),
                                               s ≤ i; ``hole_{i}_{j}_0_0`` on the base disk
tendon (spatial)   ``tendon_{i}_{j}``          tendon j = 1…n_tendons(i) of segment i
actuator           ``actuator_{i}_{j}``        motor or position servo of ``tendon_{i}_{j}``
=================  ==========================  =============================================

Tendons and actuators appear in the order of :meth:`tdcr.Robot.tendon_lengths` (segment 1
first, each in ``tendon_angles`` order), so ``data.ten_length`` equals
``robot.tendon_lengths(q, reference="base")`` and ``data.ctrl`` is indexed the same way. Bodies
and joints appear in the order of :meth:`tdcr.Robot.disk_frames` (body id 1 is ``disk_0_0``).
Units are SI (m, kg, s, N, rad).
"""

from __future__ import annotations

import math
from numbers import Integral
from typing import Any, List, Sequence, Union
from xml.sax.saxutils import quoteattr

import numpy as np

from .._validate import integer, real_scalar

__all__ = [
    "DEFAULT_BENDING_STIFFNESS",
    "MAX_BODIES",
    "actuator_name",
    "disk_counts",
    "disk_name",
    "joint_name",
    "site_name",
    "tendon_name",
    "to_mjcf",
]

#: Default flexural rigidity EI of the backbone (N·m²): about a 1.5 mm nitinol rod.
DEFAULT_BENDING_STIFFNESS = 0.01

#: Largest model :func:`to_mjcf` writes: 10⁵ bodies (disks), about 100 MB of MJCF text, far more
#: than MuJoCo compiles in reasonable time. A larger ``disks_per_segment`` is refused up front
#: instead of growing memory until the process is killed.
MAX_BODIES = 100_000

_ACTUATIONS = ("tension", "length")
_INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast", "discrete")


def disk_name(segment: int, index: int) -> str:
    """Body name of disk ``index`` (1…n) of ``segment`` (1…m); ``disk_name(0, 0)`` is the base."""
    return f"disk_{int(segment)}_{int(index)}"


def joint_name(segment: int, index: int) -> str:
    """Name of the ball joint of disk ``index`` (1…n) of ``segment`` (1…m), towards its parent."""
    return f"joint_{int(segment)}_{int(index)}"


def site_name(segment: int, tendon: int, disk_segment: int, disk_index: int) -> str:
    """Site of the hole of tendon ``tendon`` (1-based) of ``segment`` on disk
    (``disk_segment``, ``disk_index``); ``(0, 0)`` is the base disk."""
    return f"hole_{int(segment)}_{int(tendon)}_{int(disk_segment)}_{int(disk_index)}"


def tendon_name(segment: int, tendon: int) -> str:
    """Name of the spatial tendon ``tendon`` (1-based, ``tendon_angles`` order) of ``segment``."""
    return f"tendon_{int(segment)}_{int(tendon)}"


def actuator_name(segment: int, tendon: int) -> str:
    """Name of the actuator (motor or position servo) of :func:`tendon_name` (segment, tendon)."""
    return f"actuator_{int(segment)}_{int(tendon)}"


def _num(x: float) -> str:
    """Round-trip float formatting (17 significant digits where needed)."""
    x = float(x)
    if x == 0.0:
        return "0"
    return repr(x)


def _vec(*xs: float) -> str:
    return " ".join(_num(x) for x in xs)


def _per_segment(name: str, value: Any, m: int, *, allow_zero: bool) -> List[float]:
    """Broadcasts a scalar or a length-m sequence of finite non-negative (or positive) reals;
    each item is checked by :func:`tdcr._validate.real_scalar` (named ``name[i]``)."""
    ge, gt = (0.0, None) if allow_zero else (None, 0.0)
    if isinstance(value, (str, bytes)) or not (
        hasattr(value, "__iter__") and not (isinstance(value, np.ndarray) and value.ndim == 0)
    ):
        return [real_scalar(name, value, ge=ge, gt=gt)] * m
    try:
        items = list(value)
    except TypeError:
        raise TypeError(
            f"{name}: expected a real number or a sequence of {m} reals, got {type(value).__name__}"
        ) from None
    if len(items) != m:
        raise ValueError(f"{name}: expected {m} values (one per segment), got {len(items)}")
    return [real_scalar(f"{name}[{i}]", v, ge=ge, gt=gt) for i, v in enumerate(items)]


def disk_counts(robot: Any, disks_per_segment: Union[int, Sequence[int], None] = None) -> List[int]:
    """Disks per segment used by :func:`to_mjcf`.

    ``disks_per_segment`` may be an int (all segments), a sequence of m ints, or ``None``: each
    segment's ``disks``, or 10 where it declares none.
    """
    m = robot.n_segments
    if disks_per_segment is None:
        return [s.disks if s.disks is not None else 10 for s in robot.segments]
    if isinstance(disks_per_segment, (Integral, np.integer)) and not isinstance(disks_per_segment, (bool, np.bool_)):
        return [integer("disks_per_segment", disks_per_segment, ge=1)] * m
    try:
        counts = list(disks_per_segment)  # type: ignore[arg-type]
    except TypeError:
        raise TypeError(
            "disks_per_segment: expected a positive int, a sequence of m ints or None, got "
            f"{type(disks_per_segment).__name__}"
        ) from None
    if len(counts) != m:
        raise ValueError(f"disks_per_segment: expected {m} values, got {len(counts)}")
    counts = [integer(f"disks_per_segment[{i}]", c, ge=1) for i, c in enumerate(counts)]
    return counts


def _check_size(counts: Sequence[int]) -> None:
    total = sum(int(c) for c in counts)
    if total + 1 > MAX_BODIES:
        raise ValueError(
            f"disks_per_segment: {list(counts) if len(counts) <= 8 else '…'} gives a model of "
            f"{total + 1:.4g} bodies, more than tdcr.mjcf.MAX_BODIES = {MAX_BODIES:,} (the "
            f"MJCF text alone would take about {1e-9 * 1000 * total:.3g} GB)"
        )


def _gravity(value: Any) -> List[float]:
    """``gravity`` as a 3-vector (m/s²): a bool (−9.81 along z or none) or 3 finite reals."""
    if isinstance(value, (bool, np.bool_)):
        return [0.0, 0.0, -9.81] if value else [0.0, 0.0, 0.0]
    if isinstance(value, (str, bytes, Integral)) or not hasattr(value, "__len__"):
        raise TypeError(f"gravity: expected a bool or a 3-vector of reals (m/s²), got {type(value).__name__} {value!r}")
    items = list(value)
    if len(items) != 3:
        raise ValueError(f"gravity: expected a 3-vector (m/s²), got {len(items)} values")
    return [real_scalar(f"gravity[{i}]", v, unit="m/s²") for i, v in enumerate(items)]


def _per_disk(name: str, value: Any, counts: Sequence[int]) -> List[List[float]]:
    """A positive real per disk, from a scalar, one per segment (m) or one per disk (Σn)."""
    m, total = len(counts), sum(counts)
    if (
        hasattr(value, "__len__")
        and not isinstance(value, (str, bytes))
        and not (isinstance(value, np.ndarray) and value.ndim == 0)
    ):
        items = list(value)
        if len(items) == total and total != m:
            vals = [real_scalar(f"{name}[{k}]", v, gt=0.0) for k, v in enumerate(items)]
            out, k = [], 0
            for c in counts:
                out.append(vals[k : k + c])
                k += c
            return out
        if len(items) != m:
            raise ValueError(
                f"{name}: expected a real, {m} values (one per segment) or {total} "
                f"(one per moving disk), got {len(items)}"
            )
    per = _per_segment(name, value, m, allow_zero=False)
    return [[per[i]] * c for i, c in enumerate(counts)]


def to_mjcf(
    robot: Any,
    disks_per_segment: Union[int, Sequence[int], None] = None,
    bending_stiffness: Union[float, Sequence[float]] = DEFAULT_BENDING_STIFFNESS,
    actuation: str = "tension",
    gravity: Union[bool, Sequence[float]] = False,
    *,
    model_name: str = "tdcr",
    torsion_stiffness: Union[float, Sequence[float], None] = None,
    disk_mass: Union[float, Sequence[float]] = 1e-3,
    disk_radius: Union[float, Sequence[float], None] = None,
    disk_thickness: float = 2e-3,
    damping: Union[float, Sequence[float], None] = None,
    armature: float = 0.0,
    kp: float = 1e6,
    max_tension: float = 1000.0,
    timestep: float = 1e-4,
    integrator: str = "implicitfast",
) -> str:
    """MJCF XML (a string) of ``robot`` as a disk chain with spatial tendons.

    See the module docstring for the model and the element names. Does not import mujoco.

    Args:
        robot: a :class:`tdcr.Robot`. Its ``convention`` does not matter: MuJoCo disks are
            physical (torsion-free) frames.
        disks_per_segment: disks per segment (int or one per segment). ``None``: each
            segment's ``disks``, else 10.
        bending_stiffness: flexural rigidity EI per segment (N·m², scalar or one per segment,
            ≥ 0). Joint stiffness is EI/ds; 0 gives a limp chain (no static equilibrium under
            load; :mod:`tdcr.mujoco` reports it as not converged).
        actuation: ``"tension"`` (motor, ``ctrl`` = pull in N) or ``"length"`` (pull-only
            position servo, ``ctrl`` = target base-referenced tendon length in m).
        gravity: ``True`` adds gravity −9.81 m/s² along the base z axis; a 3-vector (m/s², base
            frame) sets it, e.g. ``[9.81, 0, 0]`` for a robot mounted sideways. Off by default,
            where the static equilibrium is exactly piecewise constant curvature. Anything else
            (an int, a string, 2 values) raises TypeError or ValueError.
        torsion_stiffness: torsional rigidity GJ per segment (N·m², scalar or one per segment,
            > 0), separate from ``bending_stiffness``: each disk then gets three hinges (x, y
            bending, z torsion) instead of an isotropic ball joint. ``None``: ball joints, GJ = EI.
        model_name: the ``<mujoco model=…>`` name.
        disk_mass: mass of each moving disk (kg): a scalar, one per segment, or one per moving
            disk (Σ disks_per_segment values, segment 1 first). Statics do not depend on it
            unless ``gravity``.
        disk_radius: disk radius (m) for inertia and display; ``None``: the segment's
            ``radius`` or 1.25× the largest hole radius through it.
        disk_thickness: disk thickness (m), for inertia and display only.
        damping: joint damping (N·m·s/rad, scalar or per segment); ``None``: about critical
            for one joint, 2·sqrt(k·I) with I the disk's bending inertia about the joint.
        armature: joint armature (kg·m²), for dynamics only.
        kp: position-servo gain (N/m) for ``actuation="length"``.
        max_tension: largest pull (N): the motor ``ctrlrange`` upper end, or the servo
            ``forcerange`` lower end (negated).
        timestep: simulation time step (s) written to ``<option>``.
        integrator: MuJoCo integrator written to ``<option>``.

    Every numeric option is a real number (Python or numpy ints and floats, or 0-d arrays of
    them), finite and positive (``armature``, ``bending_stiffness`` and ``damping`` may be 0);
    per-segment options take one such number or a sequence of m. Anything else raises
    TypeError or ValueError naming the option (``disk_mass[1]: …`` for an item).

    Returns:
        The MJCF document as text.
    """
    if actuation not in _ACTUATIONS:
        raise ValueError(f"actuation: expected one of {_ACTUATIONS}, got {actuation!r}")
    if integrator not in _INTEGRATORS:
        raise ValueError(f"integrator: expected one of {_INTEGRATORS}, got {integrator!r}")
    gvec = _gravity(gravity)
    m = robot.n_segments
    segs = list(robot.segments)
    counts = disk_counts(robot, disks_per_segment)
    _check_size(counts)
    ei = _per_segment("bending_stiffness", bending_stiffness, m, allow_zero=True)
    gj = (
        None if torsion_stiffness is None else _per_segment("torsion_stiffness", torsion_stiffness, m, allow_zero=False)
    )
    masses = _per_disk("disk_mass", disk_mass, counts)
    disk_thickness = real_scalar("disk_thickness", disk_thickness, unit="m", gt=0.0)
    kp = real_scalar("kp", kp, unit="N/m", gt=0.0)
    max_tension = real_scalar("max_tension", max_tension, unit="N", gt=0.0)
    timestep = real_scalar("timestep", timestep, unit="s", gt=0.0)
    armature = real_scalar("armature", armature, unit="kg·m²", ge=0.0)

    # holes through segment k: the tendons of segments k…m
    max_hole = [max(s.tendon_radius for s in segs[k:]) for k in range(m)]
    if disk_radius is None:
        radii = [float(s.radius) if s.radius is not None else 1.25 * max_hole[k] for k, s in enumerate(segs)]
    else:
        radii = _per_segment("disk_radius", disk_radius, m, allow_zero=False)
    for k in range(m):
        if radii[k] < max_hole[k]:
            raise ValueError(
                f"disk_radius: segment {k + 1} has radius {radii[k]} m, smaller than the hole "
                f"radius {max_hole[k]} m of a tendon through it"
            )
    t = float(disk_thickness)

    def inertia(k: int, mass: float) -> tuple:  # (Ixx, Izz) of a solid cylinder disk
        r = radii[k]
        return mass * (3.0 * r * r + t * t) / 12.0, 0.5 * mass * r * r

    if damping is None:
        # about critical for one joint: 2·sqrt(k·I), I the disk's bending inertia about it
        damp = []
        for k in range(m):
            ds = segs[k].length / counts[k]
            damp.append([2.0 * math.sqrt(ei[k] / ds * (inertia(k, mu)[0] + mu * (0.5 * ds) ** 2)) for mu in masses[k]])
    else:
        damp = [[x] * counts[k] for k, x in enumerate(_per_segment("damping", damping, m, allow_zero=True))]

    out: List[str] = []
    w = out.append
    w(f"<mujoco model={quoteattr(str(model_name))}>")
    w(
        "  <!-- Generated by tdcr.mjcf.to_mjcf: a disk chain with ball joints or hinge triples "
        "(stiffness EI/ds) "
        "and spatial tendons; names documented in tdcr.mjcf. Units SI. -->"
    )
    w('  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>')
    g = _vec(*gvec) if any(gvec) else "0 0 0"
    w(f'  <option timestep="{_num(timestep)}" integrator="{integrator}" gravity="{g}">')
    w('    <flag contact="disable"/>')
    w("  </option>")
    w("  <visual>")
    w('    <global azimuth="120" elevation="-20"/>')
    w("  </visual>")
    w("  <default>")
    w('    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>')
    w('    <site type="sphere" rgba="0.9 0.3 0.2 1"/>')
    w("  </default>")
    w("  <worldbody>")

    # tendon j of segment i has holes on the base disk and on every disk of segments 1..i
    def holes(indent: str, s_seg: int, s_idx: int, through: int) -> None:
        # through: index (0-based) of the segment whose disks this is (base: 0)
        for i in range(through, m):
            seg = segs[i]
            r = seg.tendon_radius
            for j, beta in enumerate(seg.tendon_angles):
                w(
                    f'{indent}<site name="{site_name(i + 1, j + 1, s_seg, s_idx)}" '
                    f'pos="{_vec(r * math.cos(beta), r * math.sin(beta), 0.0)}" '
                    f'size="{_num(0.1 * r)}"/>'
                )

    indent = "    "
    r0 = radii[0]
    w(f'{indent}<body name="{disk_name(0, 0)}" pos="0 0 0">')
    w(f'{indent}  <geom name="{disk_name(0, 0)}_geom" type="cylinder" size="{_vec(r0, 0.5 * t)}"/>')
    ds_first = segs[0].length / counts[0]
    w(
        f'{indent}  <geom name="{disk_name(0, 0)}_link" type="capsule" '
        f'fromto="{_vec(0, 0, 0, 0, 0, 0.5 * ds_first)}" size="{_num(0.1 * r0)}"/>'
    )
    holes(indent + "  ", 0, 0, 0)
    depth = 1
    for i, seg in enumerate(segs):
        n = counts[i]
        ds = seg.length / n
        k_joint = ei[i] / ds
        for k in range(1, n + 1):
            ind = indent + "  " * depth
            mu = masses[i][k - 1]
            ixx, izz = inertia(i, mu)
            w(f'{ind}<body name="{disk_name(i + 1, k)}" pos="{_vec(0, 0, ds)}">')
            common = f'pos="{_vec(0, 0, -0.5 * ds)}" damping="{_num(damp[i][k - 1])}" armature="{_num(armature)}"'
            if gj is None:
                w(
                    f'{ind}  <joint name="{joint_name(i + 1, k)}" type="ball" {common} '
                    f'stiffness="{_vec(k_joint, 0, 0)}"/>'
                )
            else:
                for axis, vec, stiff in (("x", "1 0 0", k_joint), ("y", "0 1 0", k_joint), ("z", "0 0 1", gj[i] / ds)):
                    w(
                        f'{ind}  <joint name="{joint_name(i + 1, k)}_{axis}" type="hinge" '
                        f'axis="{vec}" {common} stiffness="{_num(stiff)}"/>'
                    )
            w(f'{ind}  <inertial pos="0 0 0" mass="{_num(mu)}" diaginertia="{_vec(ixx, ixx, izz)}"/>')
            w(f'{ind}  <geom name="{disk_name(i + 1, k)}_geom" type="cylinder" size="{_vec(radii[i], 0.5 * t)}"/>')
            # half-links drawn on both sides of the disk
            w(
                f'{ind}  <geom name="{disk_name(i + 1, k)}_link0" type="capsule" '
                f'fromto="{_vec(0, 0, -0.5 * ds, 0, 0, 0)}" size="{_num(0.1 * radii[i])}"/>'
            )
            last = i == m - 1 and k == n
            if not last:
                ds_next = ds if k < n else segs[i + 1].length / counts[i + 1]
                w(
                    f'{ind}  <geom name="{disk_name(i + 1, k)}_link1" type="capsule" '
                    f'fromto="{_vec(0, 0, 0, 0, 0, 0.5 * ds_next)}" size="{_num(0.1 * radii[i])}"/>'
                )
            holes(ind + "  ", i + 1, k, i)
            depth += 1
    for d in range(depth - 1, -1, -1):
        w(indent + "  " * d + "</body>")
    w("  </worldbody>")

    w("  <tendon>")
    for i, seg in enumerate(segs):
        for j in range(len(seg.tendon_angles)):
            w(f'    <spatial name="{tendon_name(i + 1, j + 1)}" width="{_num(0.05 * seg.tendon_radius)}">')
            w(f'      <site site="{site_name(i + 1, j + 1, 0, 0)}"/>')
            for s in range(i + 1):
                for k in range(1, counts[s] + 1):
                    w(f'      <site site="{site_name(i + 1, j + 1, s + 1, k)}"/>')
            w("    </spatial>")
    w("  </tendon>")

    w("  <actuator>")
    for i, seg in enumerate(segs):
        for j in range(len(seg.tendon_angles)):
            a, tn = actuator_name(i + 1, j + 1), tendon_name(i + 1, j + 1)
            if actuation == "tension":
                w(
                    f'    <motor name="{a}" tendon="{tn}" gear="-1" ctrllimited="true" '
                    f'ctrlrange="{_vec(0, max_tension)}"/>'
                )
            else:
                w(
                    f'    <position name="{a}" tendon="{tn}" kp="{_num(kp)}" ctrllimited="false" '
                    f'forcelimited="true" forcerange="{_vec(-max_tension, 0)}"/>'
                )
    w("  </actuator>")
    w("</mujoco>")
    return "\n".join(out) + "\n"
