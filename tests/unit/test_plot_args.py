"""The plotting API's argument rule (tdcr.plot's docstring): what is drawn first, then ``ax``
(``axes``), then keyword-only options; ``figure`` keyword-only; older positional calls still
work with a DeprecationWarning and do what they did."""

from __future__ import annotations

import inspect
import warnings

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tdcr  # noqa: E402
from tdcr import plot, workspace_plot  # noqa: E402
from tdcr._positional import legacy_positional  # noqa: E402

P = inspect.Parameter
# acts on an axes rather than drawing into one: the axes is its subject, first and required
SUBJECT_FIRST = {"set_axes_equal"}


def public_plot_callables():
    """(name, callable) of every public plotting function and plot method, found by
    enumeration so that a new one is checked too."""
    found = {}
    for mod in (plot, workspace_plot):
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                found[f"{mod.__name__}.{name}"] = obj
    try:
        import tdcr.mujoco as mj
    except ImportError:  # pragma: no cover - mujoco is a test dependency
        mj = None
    if mj is not None:
        for name in mj.__all__:
            obj = getattr(mj, name)
            if inspect.isfunction(obj) and name.startswith("plot"):
                found[f"tdcr.mujoco.{name}"] = obj
    for mod in [tdcr] + ([mj] if mj is not None else []):
        for name in mod.__all__:
            cls = getattr(mod, name)
            if inspect.isclass(cls) and inspect.isfunction(getattr(cls, "plot", None)):
                found[f"{mod.__name__}.{name}.plot"] = cls.plot
    try:
        from tdcr import viz
    except ImportError:  # pragma: no cover - plotly is optional
        viz = None
    if viz is not None:
        for name in viz.__all__:
            obj = getattr(viz, name)
            if inspect.isfunction(obj):
                found[f"tdcr.viz.{name}"] = obj
    return found


def rule_violations(name, f):
    """What in f's signature breaks the rule (empty when it holds)."""
    params = list(inspect.signature(f).parameters.values())
    if params and params[0].name == "self":
        params = params[1:]
    bad = []
    for p in params:
        if p.name == "figure" and p.kind is not P.KEYWORD_ONLY:
            bad.append("figure is not keyword-only")
    target = [i for i, p in enumerate(params) if p.name in ("ax", "axes")]
    short = name.rsplit(".", 1)[-1]
    if short in SUBJECT_FIRST:
        if not (target == [0] and params[0].default is P.empty):
            bad.append("the axes it acts on is not its first, required argument")
        return bad
    if not target:
        if short.startswith("plot_"):
            bad.append("a plot_* function takes no ax")
        return bad
    i = target[0]
    ax = params[i]
    if ax.kind is not P.POSITIONAL_OR_KEYWORD or ax.default is not None:
        bad.append(f"{ax.name} is not positional-or-keyword with default None")
    for p in params[:i]:
        if p.kind is not P.POSITIONAL_OR_KEYWORD or p.default is not P.empty:
            bad.append(f"{p.name} before {ax.name} is not a required data argument")
    for p in params[i + 1 :]:
        if p.kind not in (P.KEYWORD_ONLY, P.VAR_KEYWORD):
            bad.append(f"{p.name} after {ax.name} is not keyword-only")
    return bad


def test_every_public_plot_function_follows_the_ax_rule():
    found = public_plot_callables()
    # the enumeration reaches every kind of plotting entry point
    for must in (
        "tdcr.plot.plot_robot",
        "tdcr.plot.plot_plan",
        "tdcr.plot.plot_metrics",
        "tdcr.plot.plot_workspace_slice",
        "tdcr.workspace_plot.plot_workspace_slice",
        "tdcr.plot.animate_plan",
    ):
        assert must in found
    try:
        import mujoco  # noqa: F401
    except ImportError:  # pragma: no cover - mujoco is a test dependency
        pass
    else:
        assert "tdcr.mujoco.plot_comparison" in found and "tdcr.mujoco.ExecutionReport.plot" in found
    bad = {name: v for name, f in found.items() if (v := rule_violations(name, f))}
    assert not bad, bad


def test_the_rule_check_catches_a_breach():
    """The checker fails a function with ax 5th positional (the old plot_workspace_slice)."""

    def plot_slice(result, axis="y", value=0.0, thickness=None, ax=None, color_by="m", *, s=2.0):
        pass

    def plot_new(data, ax=None, times=None):
        pass

    def plot_fig(data, ax=None, figure=None):
        pass

    def plot_noax(data, *, times=None):
        pass

    assert rule_violations("plot_slice", plot_slice)
    assert rule_violations("plot_new", plot_new) == ["times after ax is not keyword-only"]
    assert "figure is not keyword-only" in rule_violations("plot_fig", plot_fig)
    assert rule_violations("plot_noax", plot_noax) == ["a plot_* function takes no ax"]


def test_legacy_positional_maps_and_warns():
    @legacy_positional(("times", "n"))
    def f(data, ax=None, *, times=None, n=5):
        return data, ax, times, n

    assert inspect.signature(f).parameters["times"].kind is P.KEYWORD_ONLY
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert f(1, 2, times=3) == (1, 2, 3, 5)
    with pytest.warns(DeprecationWarning, match=r"times=\.\.\., n=\.\.\."):
        assert f(1, 2, 3, 4) == (1, 2, 3, 4)
    with pytest.raises(TypeError, match="multiple values"):
        f(1, 2, 3, times=4)
    with pytest.raises(TypeError, match="at most 4"):
        f(1, 2, 3, 4, 5)


@pytest.fixture(scope="module")
def ws():
    return tdcr.workspace(tdcr.Robot.uniform(3, 0.2, 0.015, radius=0.02), samples=1500, seed=1)


def test_workspace_slice_old_order_draws_the_same(ws):
    """plot_workspace_slice(result, axis, value, thickness, ax, color_by) still works (with a
    DeprecationWarning) and draws exactly what the keyword call draws."""
    fig, (a1, a2) = plt.subplots(1, 2)
    new = plot.plot_workspace_slice(ws, a1, axis="z", value=0.3, thickness=0.05, color_by="x")
    with pytest.warns(DeprecationWarning, match="axis=.*value=.*thickness=.*ax="):
        old = plot.plot_workspace_slice(ws, "z", 0.3, 0.05, a2, "x")
    assert new.axes is a1 and old.axes is a2
    assert len(new.get_offsets()) > 0
    np.testing.assert_array_equal(new.get_offsets(), old.get_offsets())
    np.testing.assert_array_equal(new.get_array(), old.get_array())
    with pytest.warns(DeprecationWarning):
        short = plot.plot_workspace_slice(ws, "z", 0.3, 0.05)
    np.testing.assert_array_equal(short.get_offsets(), new.get_offsets())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert plot.plot_workspace_slice(ws, a1).axes is a1
        assert plot.plot_workspace_slice(ws, None, axis="x").axes is not a1
    plt.close(fig)


def test_workspace_positional_color_by_warns(ws):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    new = plot.plot_workspace(ws, ax, color_by="condition")
    with pytest.warns(DeprecationWarning, match="color_by"):
        old = plot.plot_workspace(ws, ax, "condition")
    np.testing.assert_array_equal(new.get_array(), old.get_array())
    plt.close(fig)


def test_plot_plan_positional_times_warns():
    plan = tdcr.scenarios.fig4().run(method="paper")
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    times = [0.0, plan.t[-1]]
    new = plot.plot_plan(plan, ax, times=times)
    with pytest.warns(DeprecationWarning, match="times="):
        old = plot.plot_plan(plan, ax, times)
    np.testing.assert_array_equal(old.indices, new.indices)
    assert list(new.indices) == [0, len(plan.t) - 1]
    with pytest.warns(DeprecationWarning, match="times="):
        oldest = plot.plot_plan(plan, times)  # the first order: plot_plan(plan, times, ax)
    np.testing.assert_array_equal(oldest.indices, new.indices)
    assert oldest.ax is not ax
    plt.close(fig)
