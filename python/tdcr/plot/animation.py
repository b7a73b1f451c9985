"""Animations of a plan: a GIF (pillow) or an MP4 (ffmpeg), frames subsampled."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Tuple, Union

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3D

from .geometry import _grow_bounds, _plan_q, _plan_tip, set_axes_equal
from .static import RobotArtists, plot_obstacles, plot_robot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["AnimationResult", "animate_plan"]


@dataclass(frozen=True)
class AnimationResult:
    """What :func:`animate_plan` wrote: the file, the plan steps shown (``indices``), the
    frame rate (1/s), the figure (closed after writing unless ``close=False``), and the arm's
    artists and the tip trail, left at the last frame."""

    path: Path
    indices: np.ndarray
    fps: float
    figure: Figure
    robot: RobotArtists
    tip_trail: Line3D

    @property
    def n_frames(self) -> int:
        """Number of frames written."""
        return len(self.indices)


def _frame_indices(n_steps: int, max_frames: int) -> np.ndarray:
    n = max(1, min(int(n_steps), int(max_frames)))
    return np.unique(np.round(np.linspace(0, n_steps - 1, n)).astype(int))


def animate_plan(
    plan: Any,
    path: Union[str, Path],
    *,
    fps: float = 15.0,
    max_frames: int = 60,
    dpi: int = 80,
    figsize: Tuple[float, float] = (5.0, 5.0),
    tube: bool = True,
    disks: bool = False,
    tendons: bool = False,
    frames: bool = False,
    progress: bool = False,
    close: bool = True,
    **robot_kwargs: Any,
) -> AnimationResult:
    """Write an animation of a plan: a GIF (pillow) or, for a ``.mp4`` path, an MP4 (ffmpeg).

    The plan's steps are subsampled evenly to at most ``max_frames`` frames (first and last
    included), so a 1,000-step plan takes seconds. The arm, the target, the tip trail so far
    and the obstacles are drawn; the title shows the time in s.

    Args:
        plan: a :class:`tdcr.Plan`.
        path: output file, ``.gif`` or ``.mp4``; parent directories are created.
        fps: frames per second of the file.
        max_frames: the most frames to render.
        dpi: resolution of the frames (dots per inch).
        figsize: size of the frames (inches).
        tube: draw the backbone tube, as in :func:`plot_robot`.
        disks: draw the spacer disks.
        tendons: draw the tendons.
        frames: draw the frame triads.
        progress: show a tqdm progress bar while rendering (needs tqdm).
        close: close the figure after writing (it stays inspectable).
        robot_kwargs: further :func:`plot_robot` arguments.

    Returns:
        :class:`AnimationResult`.

    Raises:
        ValueError: another file suffix, or fps ≤ 0.
        RuntimeError: an MP4 was requested and ffmpeg is not on PATH.
    """
    from matplotlib.ticker import MaxNLocator

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path: expected a .gif or .mp4 file, got {path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise RuntimeError("animate_plan: writing MP4 needs ffmpeg on PATH; install ffmpeg or write a .gif instead")
    if not fps > 0:
        raise ValueError(f"fps: must be positive, got {fps!r}")

    q_all = _plan_q(plan)
    t = np.asarray(plan.t, dtype=float)
    idx = _frame_indices(len(t), max_frames)
    tip = _plan_tip(plan)
    fig = plt.figure(figsize=figsize, dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    obs = tuple(getattr(plan, "obstacles", ()) or ())
    if obs:
        plot_obstacles(obs, ax, equal=False, resolution=18)
    target = getattr(plan, "target", None)
    if target is not None:
        target = np.asarray(target, dtype=float)
        ax.plot(target[:, 0], target[:, 1], target[:, 2], color="tab:orange", lw=1.2, ls="--")
        _grow_bounds(ax, target)
    robot_kwargs.setdefault("points_per_segment", 10)
    robot_kwargs.setdefault("n_around", 12)
    art = plot_robot(
        plan.robot,
        q_all[idx[0]],
        ax,
        tube=tube,
        disks=disks,
        tendons=tendons,
        frames=frames,
        equal=False,
        **robot_kwargs,
    )
    for k in idx[1:]:
        _grow_bounds(ax, art.points(q_all[k]))
    _grow_bounds(ax, tip)
    set_axes_equal(ax)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # fewer tick labels: text dominates a frame
        axis.set_major_locator(MaxNLocator(4))
    (trail,) = ax.plot(tip[:1, 0], tip[:1, 1], tip[:1, 2], color="k", lw=1.4)
    title = ax.set_title("")

    def draw(k: int) -> None:
        art.update(q_all[k])
        trail.set_data_3d(tip[: k + 1, 0], tip[: k + 1, 1], tip[: k + 1, 2])
        title.set_text(f"t = {t[k]:.2f} s")

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(idx), desc="rendering", unit="frame")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if suffix == ".gif":
            from PIL import Image

            images = []
            for k in idx:  # one draw per frame (Animation.save draws twice)
                draw(int(k))
                fig.canvas.draw()
                buf = np.asarray(fig.canvas.buffer_rgba())  # type: ignore[attr-defined]  # Agg canvas
                images.append(
                    Image.fromarray(buf[..., :3].copy()).quantize(colors=255, method=Image.Quantize.FASTOCTREE)
                )
                if bar is not None:
                    bar.update(1)
            images[0].save(path, save_all=True, append_images=images[1:], duration=max(round(1000.0 / fps), 1), loop=0)
        else:
            from matplotlib.animation import FFMpegWriter

            writer = FFMpegWriter(fps=fps)  # type: ignore[arg-type]  # ffmpeg takes fractional rates
            with writer.saving(fig, str(path), dpi):
                for k in idx:
                    draw(int(k))
                    writer.grab_frame()
                    if bar is not None:
                        bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if close:
            plt.close(fig)
    return AnimationResult(path=path, indices=idx, fps=float(fps), figure=fig, robot=art, tip_trail=trail)
