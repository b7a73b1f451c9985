#!/usr/bin/env bash
# Set up a virtual environment, install tdcr with its plotting extras, run the Fig 5 demo.
# Usage: bash scripts/demo.sh [demo options, see python -m tdcr demo --help]
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
export CARGO_TARGET_DIR="$PWD/target"
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
python -m pip install --quiet ".[plot]"
python -m tdcr demo "$@"
