#!/usr/bin/env bash
# Execute every notebook in notebooks/ into docs/notebooks/ with its outputs kept, for the docs
# site (scripts/docs.sh) and for reading where the code is hosted. notebooks/ keeps the
# stripped copies, which the test suite executes (tests/integration/test_notebooks.py).
# Needs the docs extra and tdcr importable (an install, or PYTHONPATH=python with the built core).
# Usage: bash scripts/execute_notebooks.sh [notebook.ipynb ...]
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/notebooks
if (($#)); then notebooks=("$@"); else notebooks=(notebooks/*.ipynb); fi
export MPLBACKEND=module://matplotlib_inline.backend_inline
python -m jupyter nbconvert --to notebook --execute --output-dir docs/notebooks \
    --ExecutePreprocessor.timeout=900 --ExecutePreprocessor.kernel_name=python3 \
    "${notebooks[@]}"
# Executed at a time and place: drop what would differ between runs but carries nothing.
python - docs/notebooks/*.ipynb <<'PY'
import sys

import nbformat

for path in sys.argv[1:]:
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        cell.get("metadata", {}).pop("execution", None)
    nbformat.write(nb, path)
PY
echo "executed into docs/notebooks/: ${notebooks[*]}"
