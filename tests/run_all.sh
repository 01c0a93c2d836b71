#!/usr/bin/env bash
# The README's test command: the Rust tests (the workspace), then the Python package's tests
# (crates/pumpgrind-py/tests, pytest) against the CLI built by the first step.
#
# Needs the Rust toolchain and CPython >= 3.9 with pip (python3, or $PYTHON). Installs what
# else the Python tests need (maturin, numpy, pytest; python-control when CI=true) into a
# virtual environment under target/pyenv, builds the extension there in the dev profile
# (`maturin develop`) and runs pytest. Without python-control the interop tests are skipped
# (and say so); under CI=true its absence is a failure.
#
#   bash tests/run_all.sh            # both
#   bash tests/run_all.sh --python   # the Python part only (the CLI already built)
set -euo pipefail
cd "$(dirname "$0")/.."

if [[ "${1:-}" != "--python" ]]; then
  cargo test --workspace --locked
fi

started=$SECONDS
PYTHON=${PYTHON:-python3}
VENV=target/pyenv
if [[ ! -x "$VENV/bin/python" ]]; then
  "$PYTHON" -m venv "$VENV"
fi
# shellcheck disable=SC1091
source "$VENV/bin/activate"
packages=(maturin numpy pytest)
if [[ "${CI:-}" == "true" ]]; then
  packages+=(control)
fi
python -m pip install --quiet --disable-pip-version-check "${packages[@]}"
# The CLI the tests compare with: built by `cargo test` above (target/debug/pumpgrind).
if [[ ! -x target/debug/pumpgrind ]]; then
  cargo build --locked --bin pumpgrind
fi
maturin develop --locked --quiet
python -m pytest -ra crates/pumpgrind-py/tests
echo "python tests: $((SECONDS - started)) s (venv, extension build, pytest)"
