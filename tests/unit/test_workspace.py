"""Workspace sampling, manipulability and the headless plot helpers."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import tdcr
from tdcr._workspace import ManipulabilityResult, WorkspaceResult, manipulability, workspace


def robot(m=3, **kw):
    kw.setdefault("max_curvature", 10.0)
    return tdcr.Robot.uniform(m, 0.2, 0.015, **kw)


def test_workspace_samples_are_fk_of_limited_configurations():
    r = robot()
    w = workspace(r, samples=500, seed=4)
    assert isinstance(w, WorkspaceResult) and len(w) == 500
    assert w.points.shape == (500, 3) and w.orientations.shape == (500, 3, 3)
    assert np.all(w.q[:, 0::2] <= 10.0) and np.all(w.q[:, 0::2] >= 0)
    tips = r.forward(w.q)[:, -1]
    np.testing.assert_allclose(tips[:, :3, 3], w.points, atol=1e-14)
    np.testing.assert_allclose(tips[:, :3, :3], w.orientations, atol=1e-14)
    assert np.all(np.linalg.norm(w.points, axis=1) <= r.total_length + 1e-12)
    m = manipulability(r, w.q)
    np.testing.assert_allclose(m.yoshikawa, w.manipulability, rtol=1e-12)
    np.testing.assert_allclose(m.condition, w.condition, rtol=1e-12)
    # deterministic, independent of the parallel split: a prefix is the same samples
    w2 = workspace(r, samples=1000, seed=4)
    assert np.array_equal(w2.points[:500], w.points)
    assert not np.array_equal(workspace(r, samples=500, seed=5).points, w.points)
    with pytest.raises(ValueError, match="samples"):
        workspace(r, samples=0)


def test_manipulability_known_values():
    r = robot(2)
    # straight arm, curvature coordinates: position Jacobian rank 2 (z unreachable, S6)
    m = manipulability(r, np.zeros(4))
    assert m.yoshikawa == pytest.approx(0.0, abs=1e-15) and m.condition == np.inf
    q = np.array([3.0, 0.2, 5.0, -1.0])
    j = r.jacobian(tdcr.to_curvature(q), coordinates="curvature")[:3]
    s = np.linalg.svd(j, compute_uv=False)
    m = manipulability(r, q)
    assert m.yoshikawa == pytest.approx(np.sqrt(np.linalg.det(j @ j.T)), rel=1e-10)
    assert m.condition == pytest.approx(s[0] / s[-1], rel=1e-10)
    h = manipulability(r, q, "hybrid")  # 6 × 4: more rows than columns
    s6 = np.linalg.svd(r.jacobian(tdcr.to_curvature(q), coordinates="curvature"), compute_uv=False)
    assert h.yoshikawa == 0.0 and h.condition == pytest.approx(s6[0] / s6[-1], rel=1e-10)
    b = manipulability(r, np.stack([q, q]), coordinates="kappa_phi")
    assert isinstance(b, ManipulabilityResult) and b.yoshikawa.shape == (2,)
    with pytest.raises(ValueError, match="kind"):
        manipulability(r, q, "body")


def test_results_pickle():
    w = workspace(robot(), samples=50)
    back = pickle.loads(pickle.dumps(w))
    assert np.array_equal(back.points, w.points) and back.seed == w.seed
    assert not back.points.flags.writeable


def test_plots_headless():
    pytest.importorskip("matplotlib")
    from tdcr.workspace_plot import plot_workspace, plot_workspace_slice

    w = workspace(robot(), samples=2000, seed=1)
    art = plot_workspace(w)
    assert art.axes.name == "3d" and art.get_offsets().shape[0] == 2000
    art2 = plot_workspace_slice(w, axis="y", value=0.0, color_by="condition")
    n = int(np.sum(np.abs(w.points[:, 1]) <= 0.5 * 0.02 * np.ptp(w.points[:, 1])))
    assert art2.get_offsets().shape[0] == n > 0
    art3 = plot_workspace(w, ax=art.axes, color_by=None, color="k")
    assert art3.axes is art.axes
    art.figure.savefig(__import__("io").BytesIO(), format="png")
    with pytest.raises(ValueError, match="color_by"):
        plot_workspace(w, color_by="bogus")
    with pytest.raises(ValueError, match="ax"):
        plot_workspace(w, ax=art2.axes)


def test_paper_convention_workspace_q_is_the_robots_own():
    r = robot(3, convention="paper")
    w = workspace(r, samples=200, seed=2)
    np.testing.assert_allclose(r.forward(w.q)[:, -1, :3, 3], w.points, atol=1e-13)


def test_workspace_keeps_the_bend_limit():
    """Samples stay within |κℓ| ≤ max_bend (default π) when no max_curvature is set."""
    r = tdcr.Robot.uniform(2, 0.2, 0.001)  # κR < 1 alone would allow κℓ = 200
    w = workspace(r, samples=2000, seed=1)
    assert np.all(w.q[:, 0::2] * 0.2 <= math.pi * (1 + 1e-12))
    assert np.max(w.q[:, 0::2]) * 0.2 > 0.9 * math.pi  # the disk is filled up to the limit
    r = tdcr.Robot.uniform(2, 0.2, 0.001, max_bend=0.5)
    assert np.all(workspace(r, samples=500).q[:, 0::2] * 0.2 <= 0.5 * (1 + 1e-12))
