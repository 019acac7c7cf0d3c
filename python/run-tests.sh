#!/usr/bin/env bash
# Builds the Python package and runs its tests on a fresh machine: creates python/.venv,
# installs the build and test requirements, builds the extension into the venv with maturin
# (cargo profile `ci`), then runs pytest and the stub check (mypy.stubtest).
#
#   bash python/run-tests.sh [pytest args...]
#
# PYTHON picks the interpreter (default python3); CARGO_TARGET_DIR is honoured.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

PYTHON="${PYTHON:-python3}"
VENV="$PWD/.venv"
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:$PATH"
unset CONDA_PREFIX

python -m pip install --quiet --disable-pip-version-check -r requirements-test.txt

# Build the extension (same crates as the CLI) and install the package, editable, into the venv.
maturin develop --profile ci

# Matplotlib without a display; no bytecode in the source tree.
export MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1

python -m pytest "$@"

# The stubs must agree with the compiled module.
python -m mypy.stubtest cpgwalk._cpgwalk --allowlist stubtest-allowlist.txt
# ...and the pure-Python package must type-check against them.
python -m mypy --no-error-summary cpgwalk
