#!/usr/bin/env bash
# The main job on the embedded default task (no ../shared needed): train a privileged teacher with
# PPO for a few minutes, evaluate it, print the paper-format table row; the run folder holds
# checkpoints/, log.csv and curves.png. Extra arguments go to `haic train` (e.g. --minutes 10).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
cargo build --release -p haic
out="runs/default_teacher"
rm -rf "$out"
# A budget given here (`--minutes N`, `--iterations N`) replaces the three minutes (the CLI refuses
# an option given twice).
budget=(--minutes 3)
for a in "$@"; do
  case "$a" in --minutes | --minutes=* | --iterations | --iterations=*) budget=() ;; esac
done
# 64 envs × 32 steps in 2 mini-batches of 1024 (the paper's 8 would be 256 samples each: see README).
./target/release/haic train --task default --envs 64 --mini-batches 2 "${budget[@]}" --checkpoint-every 25 --out "$out" "$@"
./target/release/haic eval --checkpoint "$out" --episodes 8
