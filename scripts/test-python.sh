#!/usr/bin/env bash
# The Python package's tests (tests/python, pytest): builds the wheel (scripts/build-python.sh)
# into a virtual environment under target/python-venv with numpy, pytest, Gymnasium, and the
# released rsl_rl with PyTorch from PyPI (CPU is all the tests use; PyPI's Linux wheel brings its
# CUDA libraries: ≈ 5.5 GB and ≈ 3 minutes on a cold machine, once). Needs target/release/haic
# (`cargo build --release -p haic`; scripts/test.sh has built it) for the determinism test.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
venv="$PWD/target/python-venv"
if [[ ! -x "$venv/bin/python" ]]; then
  python3 -m venv "$venv"
fi
py="$venv/bin/python"
"$py" -m pip install --quiet --disable-pip-version-check "numpy>=1.21" "pytest>=7" "gymnasium>=1.0"
# The rsl_rl end-to-end test skips (and says why) when PyTorch or rsl_rl cannot be installed.
"$py" -m pip install --quiet --disable-pip-version-check "torch>=2.6" "rsl-rl-lib==6.1.0" \
  || echo "test-python: PyTorch / rsl_rl not installed; the rsl_rl test will be skipped" >&2
PYTHON="$py" bash scripts/build-python.sh
HAIC_BIN="$PWD/target/release/haic" "$py" -m pytest -q -rs tests/python "$@"
