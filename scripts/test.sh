#!/usr/bin/env bash
# Set up a virtual environment, install tdcr with its test extras, run the Rust and Python
# test suites. Usage: bash scripts/test.sh [extra pytest args]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup-venv.sh test "import tdcr, pytest, hypothesis, mujoco, matplotlib, nbclient, dask, ipywidgets"
cargo test --release --quiet
python -m pytest -q "$@"
