"""The example scripts run end to end and report what the paper's experiments require."""

import math
import runpy
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_paper_figures_example(tmp_path):
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / "paper_figures.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    for name in ("fig4", "fig5", "fig6"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        assert name in res.stdout
    rows = runpy.run_path(str(EXAMPLES / "paper_figures.py"))["main"](tmp_path / "again")
    for name, m, baseline in rows:
        assert m["max_tip_position_error_m"] < 1e-4
        if name != "fig4":
            assert m["max_tip_orientation_error_deg"] < 0.1
            assert m["min_clearance_m"] > 0 > baseline
        else:
            assert math.isnan(m["max_tip_orientation_error_deg"])
