#!/usr/bin/env bash
# Runs every test of the workspace. Installs what it needs (MuJoCo's library from PyPI) first.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
cargo test --release --workspace "$@"
