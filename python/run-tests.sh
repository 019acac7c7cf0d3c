#!/usr/bin/env bash
# Builds the Python package and runs its tests on a fresh machine: creates python/.venv,
# installs the build and test requirements, builds the extension into the venv with maturin
# (cargo profile `ci`), then runs pytest, ruff (lint and format check over the package, the
# tests, the examples and the benchmarks), the stub check (mypy.stubtest) and mypy.
#
#   bash python/run-tests.sh [pytest args...]
#   bash python/run-tests.sh --build-only     # the venv and the extension, no test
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
if [ "${1:-}" = "--build-only" ]; then
    exit 0
fi

# Matplotlib without a display; no bytecode in the source tree.
export MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1

python -m pytest "$@"

# Lint and format (python/pyproject.toml's [tool.ruff]): `ruff format .` fixes the format.
python -m ruff check .
python -m ruff format --check .

# The stubs must agree with the compiled module.
python -m mypy.stubtest cpgwalk._cpgwalk --allowlist stubtest-allowlist.txt
# ...and the pure-Python package must type-check against them.
python -m mypy --no-error-summary cpgwalk
