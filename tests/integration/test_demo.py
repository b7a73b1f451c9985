"""``python -m tdcr demo``: runs the paper's scenarios on built-in defaults and writes the
figure, the GIF and metrics.json."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("tqdm")
Image = pytest.importorskip("PIL.Image")


def scenarios():
    """tdcr.scenarios (the paper's Figs 4-6), imported when a test needs a plan."""
    from tdcr import scenarios as module

    return module


def run(args, cwd: Path, timeout: float = 300.0) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    return subprocess.run(
        [sys.executable, "-m", "tdcr", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-15)
    return a == b


def test_demo_defaults_no_animation(tmp_path: Path):
    res = run(["demo", "--no-animation"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = tmp_path / "tdcr-demo"
    assert sorted(p.name for p in out.iterdir()) == ["fig5.png", "metrics.json"]
    with Image.open(out / "fig5.png") as im:
        assert im.format == "PNG" and im.size[0] > 800 and im.size[1] > 400
    record = json.loads((out / "metrics.json").read_text())
    assert record["scenario"] == "fig5"
    assert record["files"] == ["fig5.png", "metrics.json"]
    assert record["parameters"]["n_steps"] >= 2 and record["parameters"]["dt_s"] > 0
    # the metrics are those of the scenario (run times aside), and printed as a table
    sc = scenarios().fig5()
    expected = scenarios().metrics(sc.run())
    # and the α = 0 baseline of the same scene, which collides (the paper's comparison)
    baseline = sc.run(alphas=[0.0] * len(sc.points))
    expected["baseline_alpha0_min_clearance_m"] = baseline.min_clearance
    expected["baseline_alpha0_collided"] = baseline.collided
    assert baseline.collided and record["metrics"]["baseline_alpha0_collided"] is True
    assert set(record["metrics"]) == set(expected)
    for key, value in expected.items():
        assert key in res.stdout
        if any(word in key.lower() for word in ("time", "wall", "elapsed", "per_s")):
            continue  # timings differ from run to run
        value = value.item() if isinstance(value, np.generic) else value
        if isinstance(value, float) and not math.isfinite(value):
            assert record["metrics"][key] is None
        else:
            assert same(record["metrics"][key], value), key
    assert "metrics" in res.stdout and "fig5.png" in res.stdout
    assert "planning" in res.stderr  # tqdm bars go to stderr


def test_demo_animation(tmp_path: Path):
    out = tmp_path / "out dir"
    res = run(
        ["demo", "--scenario", "fig4", "--out", str(out), "--max-frames", "6", "--fps", "5", "--no-progress"],
        cwd=tmp_path,
    )
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["fig4.gif", "fig4.png", "metrics.json"]
    with Image.open(out / "fig4.gif") as im:
        assert im.format == "GIF" and im.n_frames == 6 and im.info["duration"] == 200
    record = json.loads((out / "metrics.json").read_text())
    assert record["scenario"] == "fig4" and record["parameters"]["n_obstacles"] == 0
    assert record["files"] == ["fig4.png", "fig4.gif", "metrics.json"]
    assert "planning" not in res.stderr and "frame/s" not in res.stderr  # --no-progress


def test_demo_in_process(tmp_path: Path, capsys):
    from tdcr import cli

    assert cli.main(["demo", "--scenario", "fig6", "--out", str(tmp_path), "--no-animation", "--no-progress"]) == 0
    record = json.loads((tmp_path / "metrics.json").read_text())
    assert record["scenario"] == "fig6" and record["parameters"]["hold_orientation"] is True
    assert record["parameters"]["n_obstacles"] == 3
    assert "fig6" in capsys.readouterr().out
    json.dumps(record, allow_nan=False)  # strict JSON: no NaN or Infinity


def test_help_and_errors(tmp_path: Path):
    res = run(["demo", "--help"], cwd=tmp_path)
    assert res.returncode == 0
    for option in ("--scenario", "--out", "--no-animation", "fig4", "fig5", "fig6"):
        assert option in res.stdout
    res = run(["--help"], cwd=tmp_path)
    assert res.returncode == 0 and "demo" in res.stdout
    res = run([], cwd=tmp_path)
    assert res.returncode == 2 and "demo" in res.stdout
    res = run(["demo", "--scenario", "fig7"], cwd=tmp_path)
    assert res.returncode == 2 and "fig7" in res.stderr
    assert not (tmp_path / "tdcr-demo").exists()
