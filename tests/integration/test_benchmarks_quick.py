"""``benchmarks/run.py --quick`` runs end to end and writes its report. No timing is asserted:
the quick mode's repetition counts are far too small for its numbers to mean anything, and CI
machines are shared. Peers that are not installed are skipped by the script itself."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

RUN = Path(__file__).resolve().parents[2] / "benchmarks" / "run.py"


def test_quick_benchmark_completes_and_writes_the_table(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(RUN), "--quick", "--quiet", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    md = (tmp_path / "results.md").read_text()
    assert md.startswith("# tdcr benchmarks")
    assert "## Targets" in md
    assert "jacobian(q): hybrid tip Jacobian" in md
    assert "| 1 |" in md and "| 3 |" in md
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["settings"]["quick"] is True
    assert "jacobian|tdcr|1" in data["summary"]
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    assert (tmp_path / "results.png").stat().st_size > 0
