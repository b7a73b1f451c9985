"""Compare tdcr against MuJoCo tendon models (the ``tdcr[mujoco]`` extra).

Two kinds of MuJoCo model are compared:

* tdcr's own disk chain, written by :func:`tdcr.mjcf.to_mjcf` (see there for the model and the
  element names): :class:`MujocoChain` and :func:`compare` build, solve and compare it (the
  chain is that model read back by :func:`from_model`, its ``model_map``, with the exact robot
  it was written from);
* any model whose backbone is a serial chain of bodies carrying the sites of spatial tendons
  (a lab's MJCF, another package's generator): :func:`from_model` reads it as a
  :class:`tdcr.Robot` and returns a :class:`MujocoModelMap`, whose :meth:`~MujocoModelMap.compare`
  takes any MuJoCo state and whose :meth:`~MujocoModelMap.solve` settles it.

The pieces:

* :func:`solve_equilibrium` (module :mod:`~tdcr.mujoco.equilibrium`): MuJoCo's static
  equilibrium, ``qfrc_actuator + qfrc_passive − qfrc_bias = 0`` at ``qvel = 0``, by Newton's
  method with a finite-difference Jacobian, falling back to a damped simulation to rest. Results
  are accepted only when ``‖f‖∞`` is tiny, the equilibrium is stable and MuJoCo raised no
  warning.
* :class:`ComparisonReport` and :func:`plot_comparison` (module :mod:`~tdcr.mujoco.report`):
  each comparison names two errors, ``predicted_*`` (tdcr's prediction from the inputs against
  MuJoCo, the headline) and ``refit_*`` (the constant-curvature shape fitted to MuJoCo's own
  tendon lengths: kinematic consistency).
* :mod:`~tdcr.mujoco.prediction`: the prediction from tensions, the disk-chain statics
  :func:`tdcr.statics.statics` of the same chain, gravity and masses, or, where statics cannot
  model the MuJoCo model, the κ = M/EI fallback, named with its reason.
* :func:`execute` and :meth:`MujocoModelMap.execute`: a
  plan run through MuJoCo with dynamics, gravity and contact, reported as an
  :class:`ExecutionReport`.
* :mod:`~tdcr.mujoco.mjcf`: the MJCF writer (also importable as :mod:`tdcr.mjcf`).

This package needs the MuJoCo Python bindings, ``mujoco>=4,<5``, and imports them only when a
function needs them; without them it raises ``ImportError`` telling you to
``pip install 'tdcr[mujoco]'``.

Frames. MuJoCo disks are physical, torsion-free frames. For a robot in the paper convention
(ERRATA E17), the configuration q = [κ_i, φ_i] is mapped to the physical bending directions
ψ_i = φ_1 + … + φ_i before it drives MuJoCo, and recovered configurations are mapped back; the
paper frames then differ from the disks by the roll Rz(ψ_m), which shows as tip rotation error.

Units are SI: m, 1/m, rad, N, N·m, s.
"""

from __future__ import annotations

from ._execute import execute
from ._execution_report import ContactEvent, ExecutionReport
from ._util import import_mujoco
from .chain import MujocoChain, compare
from .equilibrium import EquilibriumResult, solve_equilibrium
from .mjcf import to_mjcf
from .model_map import MujocoModelMap, from_model
from .report import ComparisonReport, plot_comparison

__all__ = [
    "ComparisonReport",
    "ContactEvent",
    "EquilibriumResult",
    "ExecutionReport",
    "MujocoChain",
    "MujocoModelMap",
    "compare",
    "execute",
    "from_model",
    "import_mujoco",
    "plot_comparison",
    "solve_equilibrium",
    "to_mjcf",
]
