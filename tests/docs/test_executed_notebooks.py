"""docs/notebooks/ holds an executed copy of every notebook in notebooks/ (outputs kept, for the
docs site and for reading where the code is hosted): the same cells, each code cell run, no
error output. After editing a notebook, rerun ``bash scripts/execute_notebooks.sh``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SOURCES = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_every_notebook_has_an_executed_copy():
    executed = sorted(p.name for p in (ROOT / "docs" / "notebooks").glob("*.ipynb"))
    assert executed == [p.name for p in SOURCES]


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.name)
def test_executed_copy_matches_its_notebook(source):
    copy = ROOT / "docs" / "notebooks" / source.name
    cells = json.loads(source.read_text(encoding="utf-8"))["cells"]
    done = json.loads(copy.read_text(encoding="utf-8"))["cells"]
    text = ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in cells]
    done_text = ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in done]
    assert done_text == text, f"{copy.name} is stale: rerun scripts/execute_notebooks.sh"
    for k, cell in enumerate(done):
        if cell["cell_type"] != "code":
            continue
        assert cell.get("execution_count") is not None, f"{copy.name}: cell {k} was not run"
        errors = [o for o in cell.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, f"{copy.name}: cell {k} raised {errors[0].get('ename')}"
