#!/usr/bin/env bash
# Set up a virtual environment, install tdcr with its plotting extras, run the Fig 5 demo.
# Usage: bash scripts/demo.sh [demo options, see python -m tdcr demo --help]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/setup-venv.sh plot "import tdcr, matplotlib, PIL, tqdm"
python -m tdcr demo "$@"
