#!/usr/bin/env bash
# Set up a virtual environment, install tdcr with its test extras, run the Rust and Python
# test suites. Usage: bash scripts/test.sh [extra pytest args]
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
export CARGO_TARGET_DIR="$PWD/target"
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
python -m pip install --quiet --upgrade pip
python -m pip install --quiet ".[test]"
cargo test --release --quiet
python -m pytest -q "$@"
