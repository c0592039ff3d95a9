#!/usr/bin/env bash
# The main job on the embedded default task (no ../shared needed). First the trained policies that
# ship in models/default (when that folder exists): each evaluated under the table protocol next to
# the zero-action baseline. Then a fresh privileged teacher trained with PPO for a few minutes,
# evaluated, its paper-format table row printed; the run folder holds checkpoints/, log.csv and
# curves.png. Extra arguments go to `haic train` (e.g. --minutes 10).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup-mujoco.sh
cargo build --release -p haic
haic=./target/release/haic
# What ships: a trained teacher in models/default/teacher/ (a checkpoint folder that `haic eval`
# reads). None ships yet: no default policy reaches 80 % under the table protocol (issue 26).
if [ -d models/default/teacher ]; then
  echo "== the shipped default teacher (models/default/teacher), table protocol, 16 episodes"
  "$haic" eval --checkpoint models/default/teacher --episodes 16
else
  echo "note: models/default is missing (no trained default policy ships yet), so this job trains one."
fi
echo "== the trivial baseline: zero actions (standing still), table protocol, 8 episodes"
"$haic" eval --baseline zero --task default --episodes 8
out="runs/default_teacher"
rm -rf "$out"
# A budget given here (`--minutes N`, `--iterations N`) replaces the three minutes (the CLI refuses
# an option given twice).
budget=(--minutes 3)
for a in "$@"; do
  case "$a" in --minutes | --minutes=* | --iterations | --iterations=*) budget=() ;; esac
done
# 64 envs × 32 steps in 2 mini-batches of 1024 (the paper's 8 would be 256 samples each: see README).
"$haic" train --task default --envs 64 --mini-batches 2 "${budget[@]}" --checkpoint-every 25 --out "$out" "$@"
echo "== the teacher just trained, table protocol, 8 episodes"
"$haic" eval --checkpoint "$out" --episodes 8
