"""tdcr.plot renders headless (Agg) and draws what it should: the artists by part, their
coordinates against the kinematics, and axis limits that contain the robot."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3D, Poly3DCollection  # noqa: E402

import tdcr  # noqa: E402
from tdcr import plot  # noqa: E402

pytest.importorskip("PIL")
from PIL import Image  # noqa: E402

Q3 = np.array([6.0, 0.4, 8.0, 2.2, 5.0, -1.3])


@pytest.fixture(autouse=True)
def _no_show_and_close(monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("plt.show() must never be called")

    monkeypatch.setattr(plt, "show", fail)
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def robot():
    return tdcr.Robot.uniform(3, 0.2, 0.015, radius=0.02, disks=6)


def plan_q(plan):
    """The plan's configurations as [κ1, φ1, …] (what the plots draw)."""
    if getattr(plan, "coordinates", "kappa_phi") == "curvature":
        return np.asarray(tdcr.to_kappa_phi(plan.q))
    return np.asarray(plan.q)


def limits(ax):
    return np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])  # (3, 2)


def assert_contains(ax, points, margin=0.0):
    lim = limits(ax)
    pts = np.asarray(points).reshape(-1, 3)
    assert np.all(pts >= lim[:, 0] + margin - 1e-12), (pts.min(axis=0), lim)
    assert np.all(pts <= lim[:, 1] - margin + 1e-12), (pts.max(axis=0), lim)


def assert_equal_aspect(ax):
    lim = limits(ax)
    spans = lim[:, 1] - lim[:, 0]
    assert np.allclose(spans, spans[0], rtol=1e-9), spans
    assert np.allclose(ax.get_box_aspect(), ax.get_box_aspect()[0])
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]" and ax.get_zlabel() == "z [m]"


def line_xyz(line):
    return np.column_stack(line.get_data_3d())


def n_polys(coll):
    return len(coll.get_facecolor())


# ----------------------------------------------------------------------------- plot_robot


def test_import_tdcr_does_not_import_matplotlib():
    code = "import sys, tdcr; assert 'matplotlib' not in sys.modules, 'matplotlib imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_plot_robot_parts(robot):
    pps, around = 12, 10
    art = plot.plot_robot(robot, Q3, points_per_segment=pps, n_around=around)
    ax = art.ax
    m = robot.n_segments
    assert ax.name == "3d" and art.figure is ax.figure
    # backbone: one shaded tube per segment, pps × around quads each
    assert len(art.backbone) == m
    assert all(isinstance(b, Poly3DCollection) for b in art.backbone)
    assert [n_polys(b) for b in art.backbone] == [pps * around] * m
    # disks: the base disk and every segment's disks
    assert len(art.disks) == m
    assert sum(n_polys(d) for d in art.disks) == 1 + sum(s.disks for s in robot.segments)
    # tendons, frames
    assert len(art.tendons) == robot.n_tendons
    assert all(isinstance(t, Line3D) for t in art.tendons)
    assert len(art.frames) == m + 1
    assert all(len(f) == 3 and all(isinstance(a, Line3D) for a in f) for f in art.frames)
    # everything is on the axes, nothing else was added
    drawn = set(map(id, ax.collections)) | set(map(id, ax.lines))
    assert set(map(id, art.artists)) == drawn
    assert len(art.artists) == m + m + robot.n_tendons + 3 * (m + 1)
    # limits contain the robot, with its outer radius, in an equal-aspect cube
    pts = robot.backbone(Q3, 50)
    assert_contains(ax, pts, margin=0.02)
    assert_equal_aspect(ax)
    ax.figure.canvas.draw()  # renders headless


def test_tendons_pass_through_holes(robot):
    art = plot.plot_robot(robot, Q3)
    j = 0
    for i, seg in enumerate(robot.segments):
        s_end = sum(s.length for s in robot.segments[: i + 1])
        n_points = 1 + sum(s.disks for s in robot.segments[: i + 1])
        end = robot.frame_at(Q3, s_end)
        for beta in seg.tendon_angles:
            xyz = line_xyz(art.tendons[j])
            assert xyz.shape == (n_points, 3)  # straight chords between disks
            hole = np.array([seg.tendon_radius * np.cos(beta), seg.tendon_radius * np.sin(beta), 0.0, 1.0])
            np.testing.assert_allclose(xyz[-1], (end @ hole)[:3], atol=1e-12)
            np.testing.assert_allclose(xyz[0], hole[:3], atol=1e-12)  # base disk
            j += 1
    # on the arc the chords are O(ds²) longer than the disk chain's (ERRATA E7)
    lengths = robot.tendon_lengths(Q3, reference="base")
    drawn = [np.linalg.norm(np.diff(line_xyz(t), axis=0), axis=1).sum() for t in art.tendons]
    np.testing.assert_allclose(drawn, lengths, rtol=1e-2)


def test_disk_chain_tendons_have_model_lengths(robot):
    """With disk_model="chain" the drawn chords are the core's disk chord law, exactly."""
    art = plot.plot_robot(robot, Q3, disk_model="chain")
    lengths = robot.tendon_lengths(Q3, reference="base")
    drawn = [np.linalg.norm(np.diff(line_xyz(t), axis=0), axis=1).sum() for t in art.tendons]
    np.testing.assert_allclose(drawn, lengths, rtol=1e-12)
    chain = robot.disk_frames(Q3)
    R, beta = robot.segments[-1].tendon_radius, robot.segments[-1].tendon_angles[0]
    hole = np.array([R * np.cos(beta), R * np.sin(beta), 0.0, 1.0])
    np.testing.assert_allclose(line_xyz(art.tendons[-3]), (chain @ hole)[:, :3], atol=1e-12)
    with pytest.raises(ValueError, match="disk_model"):
        plot.plot_robot(robot, Q3, disk_model="beads")


def test_frames_are_forward_kinematics(robot):
    art = plot.plot_robot(robot, Q3, frame_length=0.05)
    frames = robot.forward(Q3)
    for k, triad in enumerate(art.frames):
        for a, line in enumerate(triad):  # x, y, z axes
            xyz = line_xyz(line)
            np.testing.assert_allclose(xyz[0], frames[k, :3, 3], atol=1e-12)
            np.testing.assert_allclose(xyz[1] - xyz[0], 0.05 * frames[k, :3, a], atol=1e-12)
            assert line.get_color() == ("tab:red", "tab:green", "tab:blue")[a]


def test_line_backbone_and_parts_off(robot):
    art = plot.plot_robot(robot, Q3, tube=False, disks=False, tendons=False, frames=False, points_per_segment=8)
    assert all(isinstance(b, Line3D) for b in art.backbone)
    assert art.disks == () and art.tendons == () and art.frames == ()
    assert len(art.ax.collections) == 0 and len(art.ax.lines) == robot.n_segments
    drawn = np.concatenate([line_xyz(b)[(1 if i else 0) :] for i, b in enumerate(art.backbone)])
    np.testing.assert_allclose(drawn, robot.backbone(Q3, 8), atol=1e-12)


def test_no_radius_draws_lines():
    robot = tdcr.Robot.uniform(2, 0.1, 0.01)  # radius None, no disks
    art = plot.plot_robot(robot, [3.0, 0.0, 4.0, 1.0])
    assert all(isinstance(b, Line3D) for b in art.backbone)
    # disks shown for reference: 5 per segment + base; tendons follow the arc
    assert sum(n_polys(d) for d in art.disks) == 1 + 2 * 5
    assert len(art.tendons) == 6
    assert_contains(art.ax, robot.backbone([3.0, 0.0, 4.0, 1.0]))


def test_paper_convention_physical_disks():
    segs = tdcr.Robot.uniform(2, 0.2, 0.015, radius=0.02, disks=4).segments
    paper = tdcr.Robot(segs, convention="paper")
    free = tdcr.Robot(segs)
    q = np.array([5.0, 1.0, 7.0, 0.7])
    psi = q.copy()
    psi[1::2] = np.cumsum(q[1::2])
    a = plot.plot_robot(paper, q)
    b = plot.plot_robot(free, psi)
    # the same physical disks and tendons...
    for ta, tb in zip(a.tendons, b.tendons):
        np.testing.assert_allclose(line_xyz(ta), line_xyz(tb), atol=1e-12)
    # ...but the triads are each convention's own frames: the tip is rolled by ψ_m
    tip_a = np.array([line_xyz(ln) for ln in a.frames[-1]])
    tip_b = np.array([line_xyz(ln) for ln in b.frames[-1]])
    np.testing.assert_allclose(tip_a[2], tip_b[2], atol=1e-12)  # same tangent
    assert not np.allclose(tip_a[0], tip_b[0])  # rolled x axis


def test_update_moves_artists(robot):
    art = plot.plot_robot(robot, Q3)
    q2 = np.array([2.0, -1.0, 3.0, 0.5, 9.0, 2.0])
    before = line_xyz(art.tendons[-1]).copy()
    art.update(q2)
    after = line_xyz(art.tendons[-1])
    assert not np.allclose(before, after)
    fresh = plot.plot_robot(robot, q2)
    np.testing.assert_allclose(after, line_xyz(fresh.tendons[-1]), atol=1e-12)
    for la, lb in zip(art.frames[-1], fresh.frames[-1]):
        np.testing.assert_allclose(line_xyz(la), line_xyz(lb), atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        art.update([1.0, 2.0])


def test_draws_pixels_in_segment_colours(robot):
    art = plot.plot_robot(robot, Q3, disks=False, tendons=False, frames=False, colors=["#ff0000", "#0000ff", "#00c000"])
    fig = art.figure
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)
    red = (img[..., 0] > 120) & (img[..., 1] < 60) & (img[..., 2] < 60)
    blue = (img[..., 2] > 120) & (img[..., 0] < 60) & (img[..., 1] < 60)
    green = (img[..., 1] > 100) & (img[..., 0] < 60) & (img[..., 2] < 60)
    assert red.sum() > 100 and blue.sum() > 100 and green.sum() > 100


def test_existing_axes_and_bad_axes(robot):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    art = plot.plot_robot(robot, Q3, ax)
    assert art.ax is ax and len(fig.axes) == 1
    with pytest.raises(ValueError, match="3-D"):
        plot.plot_robot(robot, Q3, plt.figure().add_subplot())
    with pytest.raises(ValueError, match="shape"):
        plot.plot_robot(robot, [0.0, 0.0])


# ----------------------------------------------------------------------------- obstacles

OBSTACLES = (
    tdcr.Sphere([0.3, 0.1, 0.2], 0.05),
    tdcr.Capsule([-0.2, 0.0, 0.1], [-0.2, 0.1, 0.4], 0.03),
    tdcr.Box([0.1, -0.3, 0.5], [0.04, 0.02, 0.06], rotation=[[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
)


def test_plot_obstacles():
    art = plot.plot_obstacles(OBSTACLES, resolution=20)
    assert len(art.surfaces) == 3 and all(isinstance(s, Poly3DCollection) for s in art.surfaces)
    assert n_polys(art.surfaces[2]) == 6  # a box has 6 faces
    assert n_polys(art.surfaces[0]) == 20 * 10
    assert set(map(id, art.ax.collections)) == set(map(id, art.surfaces))
    sphere, capsule, box = OBSTACLES
    corners = [
        sphere.center - sphere.radius,
        sphere.center + sphere.radius,
        capsule.a - capsule.radius,
        capsule.b + capsule.radius,
    ]
    R = np.asarray(box.rotation)
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                corners.append(box.center + R @ (box.half_extents * [sx, sy, sz]))
    assert_contains(art.ax, np.array(corners))
    assert_equal_aspect(art.ax)
    art.figure.canvas.draw()


def test_plot_obstacles_single_and_errors():
    art = plot.plot_obstacles(tdcr.Sphere([0, 0, 0], 0.1))
    assert len(art.surfaces) == 1
    with pytest.raises(TypeError, match="Sphere"):
        plot.plot_obstacles([object()])


def test_robot_with_obstacles(robot):
    art = plot.plot_robot(robot, Q3, obstacles=OBSTACLES)
    assert art.obstacles is not None and len(art.obstacles.surfaces) == 3
    assert len(art.artists) == 3 + 3 + 9 + 3 * 4 + 3
    assert_contains(art.ax, robot.backbone(Q3))
    assert_contains(art.ax, [OBSTACLES[0].center + OBSTACLES[0].radius])


# ----------------------------------------------------------------------------- plans


def test_plot_plan(fig5_plan):
    plan = fig5_plan
    art = plot.plot_plan(plan, n_snapshots=4)
    ax = art.ax
    T = len(plan.t)
    np.testing.assert_array_equal(art.indices, np.round(np.linspace(0, T - 1, 4)).astype(int))
    assert len(art.snapshots) == 4
    for snap, k in zip(art.snapshots, art.indices):
        np.testing.assert_array_equal(snap.q, plan_q(plan)[k])
        assert len(snap.backbone) == plan.robot.n_segments
        assert_contains(ax, plan.robot.backbone(plan_q(plan)[k]))
    tip = plan.robot.forward(plan_q(plan))[:, -1, :3, 3]
    np.testing.assert_allclose(line_xyz(art.tip_path), tip, atol=1e-12)
    np.testing.assert_allclose(line_xyz(art.target), plan.target, atol=1e-15)
    assert len(art.points) == len(plan.points)
    assert art.obstacles is not None and len(art.obstacles.surfaces) == len(plan.obstacles) >= 1
    assert_contains(ax, plan.target)
    assert_equal_aspect(ax)
    # snapshots fade in: the last is the most opaque
    alphas = [s.backbone[0].get_facecolor()[:, 3].max() for s in art.snapshots]
    assert alphas == sorted(alphas) and alphas[0] < alphas[-1]
    ax.figure.canvas.draw()


def test_plot_plan_times(fig5_plan):
    plan = fig5_plan
    times = [0.0, 0.5 * plan.t[-1], plan.t[-1]]
    art = plot.plot_plan(plan, times=times, tube=False)
    np.testing.assert_allclose(art.times, times, atol=0.51 * (plan.t[1] - plan.t[0]))
    assert len(art.snapshots) == 3
    assert all(isinstance(b, Line3D) for s in art.snapshots for b in s.backbone)
    with pytest.raises(ValueError, match="times"):
        plot.plot_plan(plan, times=[plan.t[-1] + 1.0])


def test_plot_metrics(fig5_plan):
    plan = fig5_plan
    art = plot.plot_metrics(plan)
    assert len(art.axes) == 3
    np.testing.assert_allclose(art.lines["tip_position_error"][0].get_ydata(), 1e3 * plan.tip_position_error)
    if np.any(np.isfinite(plan.tip_orientation_error)):
        np.testing.assert_allclose(
            art.lines["tip_orientation_error"][0].get_ydata(), np.degrees(plan.tip_orientation_error)
        )
    else:  # NaN: a position task, orientation free
        assert art.lines["tip_orientation_error"] == () and art.orientation_axis is None
    np.testing.assert_allclose(art.lines["clearance"][0].get_ydata(), 1e3 * plan.clearance)
    assert len(art.lines["alphas"]) == plan.alphas.shape[1] == len(plan.points)
    for k, line in enumerate(art.lines["alphas"]):
        np.testing.assert_allclose(line.get_ydata(), plan.alphas[:, k])
        np.testing.assert_allclose(line.get_xdata(), plan.t)
    assert art.axes[-1].get_xlabel() == "t [s]"
    assert "[mm]" in art.axes[0].get_ylabel() and "[mm]" in art.axes[1].get_ylabel()
    # the clearance panel's y range shows the data
    lo, hi = art.axes[1].get_ylim()
    assert lo <= 1e3 * plan.clearance.min() and hi >= 1e3 * plan.clearance.max()
    art.figure.canvas.draw()


def test_plot_metrics_orientation_held(fig6_plan):
    plan = fig6_plan  # orientation held: its error is plotted (deg)
    art = plot.plot_metrics(plan)
    assert np.all(np.isfinite(plan.tip_orientation_error))
    (line,) = art.lines["tip_orientation_error"]
    np.testing.assert_allclose(line.get_ydata(), np.degrees(plan.tip_orientation_error))
    assert line.axes is art.orientation_axis and "[deg]" in art.orientation_axis.get_ylabel()
    assert len(art.lines["clearance"]) == 1 and len(art.lines["alphas"]) == len(plan.points)


def test_plot_metrics_without_obstacles_draws_no_empty_panel(fig4_plan):
    art = plot.plot_metrics(fig4_plan)
    assert np.all(np.isinf(fig4_plan.clearance)) and len(fig4_plan.points) == 0
    assert art.panels == plot.metrics_panels(fig4_plan) == ("tip_error",)
    assert len(art.axes) == 1 and len(art.figure.axes) == 1
    assert art.lines["clearance"] == () and art.lines["alphas"] == ()
    assert "no obstacles" in art.axes[0].get_title()
    assert "no characteristic points" in art.axes[0].get_title()
    assert art.axes[0].get_xlabel() == "t [s]"
    with pytest.raises(ValueError, match="expected 1 axes"):
        plot.plot_metrics(fig4_plan, axes=[plt.figure().add_subplot() for _ in range(3)])


def test_plot_metrics_into_a_subfigure(fig5_plan):
    fig = plt.figure()
    left, right = fig.subfigures(1, 2)
    art = plot.plot_metrics(fig5_plan, figure=right)
    assert art.panels == ("tip_error", "clearance", "alphas")
    assert all(a.get_figure(root=False) is right for a in art.axes)
    with pytest.raises(ValueError, match="figure"):
        plot.plot_metrics(fig5_plan, axes=art.axes, figure=left)


def test_set_axes_equal_keeps_tick_labels_few(robot):
    art = plot.plot_robot(robot, Q3)
    art.figure.canvas.draw()
    for axis in (art.ax.xaxis, art.ax.yaxis, art.ax.zaxis):
        lo, hi = axis.get_view_interval()
        ticks = [t for t in axis.get_majorticklocs() if lo - 1e-12 <= t <= hi + 1e-12]
        assert 3 <= len(ticks) <= 6


def test_animate_plan_gif(fig5_plan, tmp_path):
    plan = fig5_plan
    path = tmp_path / "sub" / "plan.gif"
    res = plot.animate_plan(plan, path, fps=10, max_frames=12, tube=False)
    assert res.path == path and path.is_file()
    assert res.n_frames == 12 and res.indices[0] == 0 and res.indices[-1] == len(plan.t) - 1
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 12
        assert im.info["duration"] == 100
    # the artists are left at the last frame: the trail ends at the final tip
    tip = plan.robot.forward(plan_q(plan))[:, -1, :3, 3]
    np.testing.assert_allclose(line_xyz(res.tip_trail), tip, atol=1e-12)
    np.testing.assert_allclose(line_xyz(res.robot.backbone[-1])[-1], tip[-1], atol=1e-12)


def test_animate_plan_default_renders_60_frames_once_each(fig5_plan, tmp_path, monkeypatch):
    """A 1,000-step plan is subsampled to max_frames (default 60) evenly spaced frames, first
    and last included, and each is rendered once: the work that sets the time (the time itself
    is measured in benchmarks/plot.py)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    assert len(fig5_plan.t) >= 1000
    draws = []
    real_draw = FigureCanvasAgg.draw

    def counting_draw(self, *args, **kwargs):
        draws.append(self.figure)
        return real_draw(self, *args, **kwargs)

    monkeypatch.setattr(FigureCanvasAgg, "draw", counting_draw)
    res = plot.animate_plan(fig5_plan, tmp_path / "default.gif")
    assert res.n_frames == 60 and len(draws) == 60
    assert all(f is res.figure for f in draws)
    idx = res.indices
    assert idx[0] == 0 and idx[-1] == len(fig5_plan.t) - 1
    assert np.ptp(np.diff(idx)) <= 1  # evenly spaced
    with Image.open(res.path) as im:
        assert im.n_frames == 60


def test_animate_plan_errors(fig5_plan, tmp_path, monkeypatch):
    with pytest.raises(ValueError, match="gif"):
        plot.animate_plan(fig5_plan, tmp_path / "x.avi")
    monkeypatch.setattr(plot.animation.shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="ffmpeg"):
        plot.animate_plan(fig5_plan, tmp_path / "x.mp4")


# ----------------------------------------------------------------------------- interactive


def test_interactive_needs_ipywidgets(robot, monkeypatch):
    monkeypatch.setitem(sys.modules, "ipywidgets", None)  # import fails
    with pytest.raises(ImportError, match=r"tdcr\[interactive\]"):
        plot.interactive(robot)


def test_interactive_config(robot):
    pytest.importorskip("ipywidgets")
    view = plot.interactive(robot, q0=Q3)
    assert len(view.sliders) == robot.n_config
    np.testing.assert_allclose(view.q, Q3)
    before = line_xyz(view.artists.tendons[-1]).copy()
    image = view.widget.children[-1]  # inline backend: the figure as a PNG Image widget
    png = image.value
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    view.sliders[4].value = 1.0  # κ3
    assert image.value != png  # redrawn
    q = Q3.copy()
    q[4] = 1.0
    np.testing.assert_allclose(view.q, q)
    after = line_xyz(view.artists.tendons[-1])
    assert not np.allclose(before, after)
    np.testing.assert_allclose(after, line_xyz(plot.plot_robot(robot, q).tendons[-1]), atol=1e-12)
    assert view.figure is view.artists.figure
    assert_contains(view.artists.ax, robot.backbone(q))


def test_interactive_tendons(robot):
    pytest.importorskip("ipywidgets")
    view = plot.interactive(robot, mode="tendons", q0=Q3, disks=False)
    assert view.mode == "tendons" and len(view.sliders) == robot.n_tendons
    np.testing.assert_allclose(view.q, Q3, atol=1e-9)
    q2 = np.array([3.0, 1.0, 2.0, -2.0, 4.0, 0.5])
    for s, length in zip(view.sliders, robot.tendon_lengths(q2, "segment")):
        s.value = float(length)
    np.testing.assert_allclose(view.q, q2, atol=1e-6)
    assert view.status == "lengths admissible"
    view.sliders[0].value = view.sliders[0].value + 1e-3  # breaks Σl = const (ERRATA S8)
    assert "least-squares" in view.status
    with pytest.raises(ValueError, match="mode"):
        plot.interactive(robot, mode="joints")


def test_ax_comes_right_after_what_is_drawn(fig5_plan):
    """plot_plan(plan, ax) like plot_robot(robot, q, ax) and plot_obstacles(obs, ax): ax is
    the argument after the drawn object(s); the old plot_plan(plan, times, ax) still works,
    with a DeprecationWarning, and draws the same snapshots."""
    import matplotlib.pyplot as plt

    plan = fig5_plan
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    assert plot.plot_plan(plan, ax).ax is ax
    assert plot.plot_robot(plan.robot, plan_q(plan)[0], ax).ax is ax
    assert plot.plot_obstacles(plan.obstacles, ax).ax is ax
    times = [0.0, plan.t[-1]]
    new = plot.plot_plan(plan, ax, times=times)
    with pytest.warns(DeprecationWarning, match=r"pass times=\.\.\., ax=\.\.\. by keyword"):
        old = plot.plot_plan(plan, times, ax)
    with pytest.warns(DeprecationWarning):
        old_none = plot.plot_plan(plan, None, ax)
    assert old.ax is ax and old_none.ax is ax
    np.testing.assert_array_equal(old.indices, new.indices)
    plt.close(fig)
