#!/usr/bin/env bash
# Checks the formatting (`cargo fmt --check`) and clippy's lints (every warning an error), runs every
# test of the workspace, then the Python package's (scripts/test-python.sh). Installs what it needs
# (MuJoCo's library from PyPI; Debian's CycloneDDS for the interop test, which skips without it;
# Mesa's EGL and ffmpeg for the render tests, which skip without EGL; Slurm and munge for the sweep
# test, which skips without them; a Python virtual environment with numpy, pytest, Gymnasium,
# PyTorch and rsl_rl) first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
bash scripts/setup-cyclonedds.sh
bash scripts/setup-render.sh
# A one-machine Slurm for the sweep test (crates/haic/tests/sweep.rs, which skips without it);
# the daemons it starts are stopped when the tests end.
bash scripts/setup-slurm.sh </dev/null
trap 'bash scripts/setup-slurm.sh stop' EXIT
# Style and lints first (issue 28): the formatter's check, and clippy with every warning an error.
# A fresh rustup toolchain may lack the two components; add them where rustup is present.
if command -v rustup >/dev/null 2>&1; then
  rustup component add rustfmt clippy >/dev/null 2>&1 || true
fi
cargo fmt --all --check
cargo fmt --manifest-path crates/python/Cargo.toml --check
cargo clippy --release --workspace --all-targets -- -D warnings
cargo test --release --workspace "$@"
bash scripts/test-python.sh
