#!/usr/bin/env bash
# Runs every test of the workspace, then the Python package's (scripts/test-python.sh). Installs
# what it needs (MuJoCo's library from PyPI; Debian's CycloneDDS for the interop test, which skips
# without it; Mesa's EGL and ffmpeg for the render tests, which skip without EGL; a Python virtual
# environment with numpy, pytest, Gymnasium, PyTorch and rsl_rl) first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
bash scripts/setup-cyclonedds.sh
bash scripts/setup-render.sh
cargo test --release --workspace "$@"
bash scripts/test-python.sh
