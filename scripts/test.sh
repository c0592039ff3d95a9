#!/usr/bin/env bash
# Runs every test of the workspace, then the Python package's (scripts/test-python.sh). Installs
# what it needs (MuJoCo's library from PyPI; Debian's CycloneDDS for the interop test, which skips
# without it; Mesa's EGL and ffmpeg for the render tests, which skip without EGL; Slurm and munge
# for the sweep test, which skips without them; a Python virtual environment with numpy, pytest,
# Gymnasium, PyTorch and rsl_rl) first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
bash scripts/setup-cyclonedds.sh
bash scripts/setup-render.sh
# A one-machine Slurm for the sweep test (crates/haic/tests/sweep.rs, which skips without it);
# the daemons it starts are stopped when the tests end.
bash scripts/setup-slurm.sh </dev/null
trap 'bash scripts/setup-slurm.sh stop' EXIT
cargo test --release --workspace "$@"
bash scripts/test-python.sh
