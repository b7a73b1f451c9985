"""The comparison report: :class:`ComparisonReport` and :func:`plot_comparison`."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from .equilibrium import EquilibriumResult


@dataclass(frozen=True)
class ComparisonReport:
    """One tdcr-vs-MuJoCo comparison (from :func:`compare` or :meth:`MujocoChain.compare`).

    All arrays are read-only copies; configurations use the robot's convention and the layout
    q = [κ1, φ1, κ2, φ2, …] (1/m, rad). Lengths in m, tensions in N, angles in rad.

    Attributes:
        mode: ``"tensions"``, ``"lengths"`` or ``"q"`` (MuJoCo joints driven from q, no solve).
        convention: the robot's frame convention.
        actuation: the MJCF actuation, ``"tension"`` or ``"length"``.
        disks_per_segment: disks per segment of the MuJoCo chain.
        inputs: the tensions (N), base-referenced target lengths (m) or q given.
        converged: the MuJoCo equilibrium was found and tdcr's own law (``model_law``)
            represents it (always True in mode ``"q"``).
        reason: why it converged or not, and any recovery that failed (see below).
        solve_time: wall time of the equilibrium solve (s), 0 in mode ``"q"``.
        equilibrium: the :class:`EquilibriumResult`, or None in mode ``"q"``.
        disk_frames: MuJoCo disk frames (1 + Σn, 4, 4): base disk, then each disk.
        tendon_lengths: MuJoCo tendon lengths (n_tendons,), base-referenced (``ten_length``).
        segment_tendon_lengths: each tendon's length inside its own segment (n_tendons,), from
            the MuJoCo hole sites.
        tensions: tendon pulls at the solution (n_tendons,), N; NaN in mode ``"q"``.
        q_predicted: the constant-curvature prediction the solver started from (tensions:
            κ = M/EI; lengths: tdcr's disk-law configuration of the targets; q: q).
        q_continuous: (κ, φ) recovered from the MuJoCo tendon lengths by the continuous law
            (26), (31): for disk chords it returns 2·tan(δ/2)/ds instead of κ (ERRATA E7).
        q_disk: (κ, φ) recovered by the chord-corrected (disk) law, δ = 2·atan(κ′ds/2): the
            exact configuration of an equilibrium without gravity.
        q_model: the q at which tdcr's FK is evaluated: q itself in mode ``"q"``, else tdcr's
            own length law for this robot per segment (``model_law``).
        model_law: ``"input"``, ``"disk"`` (every segment has ``disks``), ``"continuous"`` (no
            segment has) or ``"mixed"``.
        tip_position_error: ‖p_tip(tdcr forward(q_model)) − p(MuJoCo end disk)‖ (m).
        tip_rotation_error: angle between the two tip rotations (rad).
        max_disk_position_error: largest distance between a MuJoCo disk and the tdcr
            constant-curvature backbone point at the same arc length (m).
        chain_position_error, chain_rotation_error: largest position (m) and rotation (rad)
            error of tdcr's discrete-chain FK (``disk_frames`` of the torsion-free robot with
            these disks, at q_model) against the MuJoCo disks.
        circle_fit_residual: per segment, the largest distance of its MuJoCo disk centres
            (with its base disk) from their best-fit circle (m).
        tdcr_frames: tdcr ``forward(q_model)`` (m + 1, 4, 4).
        tdcr_backbone: tdcr ``backbone(q_model)`` points (K, 3).

    Recovery failures. The MuJoCo chain can curl beyond what a constant-curvature segment
    represents (κR ≥ 1 for a tendon, e.g. a very soft chain or an infeasible length target).
    The recovered configuration of such a law is then NaN and the reason says so; if it is
    the law of ``q_model`` (modes ``"tensions"`` and ``"lengths"``), ``q_model``,
    ``tdcr_frames``, ``tdcr_backbone`` and the five errors are NaN too and ``converged`` is
    False. The report is still returned: no exception is raised for a MuJoCo state.
    """

    mode: str
    convention: str
    actuation: str
    disks_per_segment: Tuple[int, ...]
    inputs: np.ndarray
    converged: bool
    reason: str
    solve_time: float
    equilibrium: Optional[EquilibriumResult]
    disk_frames: np.ndarray
    tendon_lengths: np.ndarray
    segment_tendon_lengths: np.ndarray
    tensions: np.ndarray
    q_predicted: np.ndarray
    q_continuous: np.ndarray
    q_disk: np.ndarray
    q_model: np.ndarray
    model_law: str
    tip_position_error: float
    tip_rotation_error: float
    max_disk_position_error: float
    chain_position_error: float
    chain_rotation_error: float
    circle_fit_residual: np.ndarray
    tdcr_frames: np.ndarray
    tdcr_backbone: np.ndarray



def plot_comparison(report: ComparisonReport, ax: Any = None, *, show_disks: bool = True) -> Dict[str, Any]:
    """Overlays tdcr's constant-curvature backbone and the MuJoCo disk chain of ``report``.

    Draws on ``ax`` (a 3-D axes; a 2-D axes gets the x–z projection), or on a new
    ``matplotlib.figure.Figure`` (no pyplot, so it is safe headless) when ``ax`` is None. Never
    calls ``plt.show()``.

    Returns:
        A dict of the artists: ``"tdcr"`` (backbone line), ``"mujoco"`` (disk-centre polyline),
        ``"disks"`` (disk-centre markers, if ``show_disks``), ``"tip"`` (the two tips), and
        ``"ax"``.
    """
    if ax is None:
        from matplotlib.figure import Figure  # noqa: PLC0415

        fig = Figure(figsize=(5, 5))
        ax = fig.add_subplot(projection="3d")
    three_d = hasattr(ax, "zaxis")
    bb = np.asarray(report.tdcr_backbone)
    pts = np.asarray(report.disk_frames)[:, :3, 3]
    tip = np.asarray(report.tdcr_frames)[-1, :3, 3]
    artists: Dict[str, Any] = {}
    status = "" if report.converged else " (not converged)"
    if three_d:
        (artists["tdcr"],) = ax.plot(bb[:, 0], bb[:, 1], bb[:, 2], "-", lw=2, color="C0",
                                     label="tdcr (constant curvature)")
        (artists["mujoco"],) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "--", lw=1, color="C3",
                                       label=f"MuJoCo disk chain{status}")
        if show_disks:
            (artists["disks"],) = ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "o", ms=3, color="C3")
        (artists["tip"],) = ax.plot([tip[0], pts[-1, 0]], [tip[1], pts[-1, 1]],
                                    [tip[2], pts[-1, 2]], "k*", ms=8)
        allp = np.vstack([bb, pts])
        allp = allp[np.all(np.isfinite(allp), axis=1)]  # (NaN tdcr side: not compared)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        c, r = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-6)
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[1] - r, c[1] + r)
        ax.set_zlim(c[2] - r, c[2] + r)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    else:
        (artists["tdcr"],) = ax.plot(bb[:, 0], bb[:, 2], "-", lw=2, color="C0",
                                     label="tdcr (constant curvature)")
        (artists["mujoco"],) = ax.plot(pts[:, 0], pts[:, 2], "--", lw=1, color="C3",
                                       label=f"MuJoCo disk chain{status}")
        if show_disks:
            (artists["disks"],) = ax.plot(pts[:, 0], pts[:, 2], "o", ms=3, color="C3")
        (artists["tip"],) = ax.plot([tip[0], pts[-1, 0]], [tip[2], pts[-1, 2]], "k*", ms=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)")
    ax.set_title(f"tip error {1e3 * report.tip_position_error:.3g} mm, "
                 f"{math.degrees(report.tip_rotation_error):.3g}°")
    ax.legend(loc="best", fontsize="small")
    artists["ax"] = ax
    return artists