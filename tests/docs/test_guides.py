"""The user guides' examples run and report success (docs/guides/*.md)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

GUIDES = Path(__file__).resolve().parents[2] / "docs" / "guides"


@pytest.mark.parametrize("name", ["planning", "statics", "mujoco"])
def test_guide_examples_run(name, capsys):
    if name == "mujoco":
        pytest.importorskip("mujoco")
    code = "\n".join(re.findall(r"```python\n(.*?)```", (GUIDES / f"{name}.md").read_text(), re.S))
    assert code
    exec(compile(code, f"docs/guides/{name}.md", "exec"), {})
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("True "), first


def test_plotting_guide_example_runs_without_deprecation_warnings():
    """docs/guides/plotting.md's example runs headless and follows its own argument rule (no
    DeprecationWarning from an old argument order)."""
    import warnings

    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    code = "\n".join(re.findall(r"```python\n(.*?)```", (GUIDES / "plotting.md").read_text(), re.S))
    assert "plot_plan(plan, ax3d" in code
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        exec(compile(code, "docs/guides/plotting.md", "exec"), {})
    plt.close("all")
