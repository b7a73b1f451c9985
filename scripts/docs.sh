#!/usr/bin/env bash
# Build the documentation site into site/ (mkdocs.yml): the guides in docs/, the executed
# notebooks in docs/notebooks/ (scripts/execute_notebooks.sh writes them) and the API reference
# from the docstrings (mkdocstrings; Sphinx roles are turned into links by
# scripts/griffe_roles.py). Offline: nothing is fetched. Strict: a broken link or reference fails.
# Needs the docs extra. Usage: bash scripts/docs.sh [mkdocs build options]
set -euo pipefail
cd "$(dirname "$0")/.."
if ! compgen -G "docs/notebooks/*.ipynb" >/dev/null; then
    echo "docs/notebooks/ is empty: run scripts/execute_notebooks.sh first" >&2
    exit 1
fi
python -m mkdocs build --strict "$@"
echo "site built in site/ (open site/index.html)"
