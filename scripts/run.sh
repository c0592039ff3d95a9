#!/usr/bin/env bash
# The main job on the embedded default: no files from ../shared are needed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
cargo build --release -p haic
./target/release/haic stand "$@"
