"""The package's shape: one version, import paths that keep working, no test code shipped, and
modules a reader can take in (under about 700 lines)."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import tdcr

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = Path(tdcr.__file__).resolve().parent


def test_version_is_the_cargo_version():
    cargo = (ROOT / "Cargo.toml").read_text()
    package = cargo.split("[package]", 1)[1].split("\n[", 1)[0]
    (version,) = re.findall(r'^version\s*=\s*"([^"]+)"', package, re.M)
    assert tdcr.__version__ == version
    pyproject = (ROOT / "pyproject.toml").read_text()
    project = pyproject.split("[project]", 1)[1].split("\n[", 1)[0]
    assert re.search(r'^dynamic\s*=\s*\["version"\]', project, re.M)
    assert not re.search(r"^version\s*=", project, re.M)  # written once, in Cargo.toml


@pytest.mark.parametrize(
    "module, names",
    [
        (
            "tdcr.plot",
            [
                "plot_robot",
                "plot_obstacles",
                "plot_plan",
                "plot_metrics",
                "metrics_panels",
                "animate_plan",
                "interactive",
                "set_axes_equal",
                "plot_workspace",
                "plot_workspace_slice",
                "RobotArtists",
                "MetricsArtists",
                "AnimationResult",
            ],
        ),
        ("tdcr.workspace_plot", ["plot_workspace", "plot_workspace_slice"]),
    ],
)
def test_plot_import_paths(module, names):
    mod = importlib.import_module(module)
    for name in names:
        assert callable(getattr(mod, name)), name
    assert tdcr.workspace_plot.plot_workspace is tdcr.plot.workspace.plot_workspace


def test_plot_comparison_is_loaded_from_the_mujoco_bridge():
    pytest.importorskip("mujoco")
    from tdcr import mujoco

    assert tdcr.plot.plot_comparison is mujoco.plot_comparison
    with pytest.raises(AttributeError, match="no_such_name"):
        tdcr.plot.no_such_name  # noqa: B018


def test_import_tdcr_loads_neither_matplotlib_nor_mujoco():
    code = "import sys, tdcr; print(sorted(m for m in ('matplotlib', 'mujoco') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_test_oracle_is_not_shipped():
    assert not (PACKAGE / "reference.py").exists()
    with pytest.raises(AttributeError):
        tdcr.reference  # noqa: B018


# Modules still over the bound, each being split elsewhere; remove an entry when it lands.
OVERSIZED: set = set()


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_stay_under_700_lines(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    if path.name in OVERSIZED and path.parent == PACKAGE:
        assert n > 720, f"{path.name} is {n} lines now: remove it from OVERSIZED"
        pytest.xfail(f"{path.name} ({n} lines) is being split")
    assert n <= 720, f"{path.relative_to(PACKAGE)}: {n} lines"


def test_plot_without_matplotlib_says_how_to_install_it():
    code = (
        "import sys; sys.modules['matplotlib'] = None\n"
        "try:\n    import tdcr.plot\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "pip install 'tdcr[plot]'" in out.stdout
