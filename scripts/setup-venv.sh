# Sourced by demo.sh and test.sh: creates .venv if needed and installs tdcr with the extras
# in $1 unless this exact source tree is installed there already (so the Rust core is built
# once, even when both scripts run).
set -euo pipefail
PYTHON=${PYTHON:-python3}
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
extras=$1
check=$2
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
. .venv/bin/activate
stamp=$( (git ls-files -s src python Cargo.toml Cargo.lock pyproject.toml 2>/dev/null || true; \
          git diff HEAD -- src python Cargo.toml pyproject.toml 2>/dev/null || true) | sha1sum | cut -c1-40)
marker=.venv/.tdcr-source
if [ "$(cat "$marker" 2>/dev/null)" = "$stamp" ] && python -c "$check" 2>/dev/null; then
  echo "tdcr is already installed in .venv from this source tree"
else
  python -m pip install --quiet --upgrade pip
  python -m pip install --quiet ".[$extras]"
  echo "$stamp" > "$marker"
fi
