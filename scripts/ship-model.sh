#!/usr/bin/env bash
# Ships a trained policy into models/<task>/: what a user needs to run it without training.
#
#   bash scripts/ship-model.sh teacher TASK CHECKPOINT    # a teacher run folder, best/ckpt_*.bin or file
#   bash scripts/ship-model.sh student TASK CHECKPOINT    # a stage-1 or stage-2 run (its student acts)
#
# TASK names the folder; the policy is evaluated on its checkpoint's own task (for a student's
# sim2sim row it must be that task's name or file).
#
# Writes, for ROLE (teacher or student), into models/<task>/:
#   ROLE/               the compact checkpoint (`haic checkpoint compact`: networks, normalizers,
#                       counters, meta.json; no Adam moments, no env states; a stage-2 student
#                       `--policy-only`: its actor and EMA world model alone) with the run's
#                       config.toml, curves.png and log.csv: `haic eval --checkpoint models/T/ROLE`,
#                       `haic render`, `haic export`, `haic report`, `haic train --teacher
#                       models/T/teacher` read it
#   ROLE.json           its contract (`haic export`); a student also gets student.onnx and
#                       student.haic (the deploy runtime's artifact). A teacher reads privileged
#                       observations no robot has, so it ships no artifact, and no ONNX by default
#                       (3.7 MB on push_cart; `haic export --checkpoint models/T/teacher` writes it)
#   ROLE/eval/ckpt_<iter>_randomized_64.json   the table protocol: 64 seeded episodes from frame 0
#                       under the training randomization, deterministic actions (where `haic
#                       report` reads its cached evaluation: docs/results/paper_tables.md)
#   ROLE/eval/ckpt_<iter>_nominal_16.json      16 episodes under nominal physics (the diagnostic)
#   student_sim2sim.json     a student's artifact through the deploy stack (8 nominal episodes)
#   ROLE.gif            one randomized episode from frame 0 (seed 0), 6 s, with the reference ghost
#
# A model is replaced only when the new one is better under the table protocol (success rate,
# then mean episode length); SHIP_FORCE=1 replaces it anyway.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -eq 3 ] || { echo "usage: $0 teacher|student TASK CHECKPOINT" >&2; exit 2; }
role=$1 task=$2 ckpt=$3
case "$role" in teacher | student) ;; *) echo "$0: ROLE must be teacher or student, not $role" >&2; exit 2 ;; esac
haic="${HAIC:-./target/release/haic}"
[ -x "$haic" ] || { echo "$0: $haic is missing: cargo build --release -p haic" >&2; exit 2; }
out="models/$task"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/ship_${task}_${role}.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# The run's config.toml, log.csv and curves.png ship beside the weights (`haic checkpoint compact`
# copies them from the run folder around the checkpoint): refuse a checkpoint outside one.
if [ -d "$ckpt" ]; then run="$ckpt"; else
  case "$(basename "$(dirname "$ckpt")")" in checkpoints | best) run="$(dirname "$(dirname "$ckpt")")" ;; *) run="" ;; esac
fi
if [ -z "$run" ] || [ ! -f "$run/config.toml" ] || [ ! -f "$run/log.csv" ]; then
  echo "$0: $ckpt: expected a run folder or RUN/checkpoints/ckpt_*.bin or RUN/best/ckpt_*.bin with RUN/config.toml and RUN/log.csv beside it (they ship with the weights); copy the checkpoint (.bin and .json) into such a folder first" >&2
  exit 2
fi

echo "== $role of $task from $ckpt: the table protocol (64 episodes)"
"$haic" eval --checkpoint "$ckpt" --actor "$role" --episodes 64 --json >"$tmp/eval.json"
better=$(python3 - "$tmp/eval.json" "$out/$role/eval" <<'EOF'
import glob, json, sys
new = json.load(open(sys.argv[1]))
key = lambda d: (d["success_rate"], d["mean_episode_length"])
old = [json.load(open(f)) for f in glob.glob(sys.argv[2] + "/*_randomized_64.json")]
old = old[0] if old else None
print(f"new: {100 * new['success_rate']:.1f} %, {new['mean_episode_length']:.1f} steps", file=sys.stderr)
if old is not None:
    print(f"shipped: {100 * old['success_rate']:.1f} %, {old['mean_episode_length']:.1f} steps", file=sys.stderr)
print("yes" if old is None or key(new) > key(old) else "no")
EOF
)
if [ "$better" != yes ] && [ "${SHIP_FORCE:-0}" != 1 ]; then
  echo "$0: not better than the shipped $role under the table protocol: $out is left as it is" >&2
  exit 1
fi

echo "== compact checkpoint"
# A stage-2 student ships policy-only (its actor, normalizer and EMA world model: no critic, no
# frozen teacher, no online world model; 5.7 of 19.0 MB on default); anything else compact.
only=""
if [ "$role" = student ] && grep -q '"stage2"' "$(ls "${ckpt%.bin}".json 2>/dev/null || ls -d "$ckpt"/checkpoints/ckpt_*.json | tail -n 1)"; then
  only="--policy-only"
fi
"$haic" checkpoint compact --checkpoint "$ckpt" --out "$tmp/$role" $only
# A long run's log is thinned to at most 2000 rows (scripts/thin-log.py); the full log stays in the
# run folder.
python3 scripts/thin-log.py "$tmp/$role/log.csv"
echo "== export"
"$haic" export --checkpoint "$tmp/$role" --out "$tmp/$role.onnx"
[ "$role" = teacher ] && rm -f "$tmp/teacher.onnx"
stem="$(basename "$(ls "$tmp/$role"/checkpoints/ckpt_*.bin)" .bin)"
mkdir -p "$tmp/$role/eval"
mv "$tmp/eval.json" "$tmp/$role/eval/${stem}_randomized_64.json"
echo "== nominal physics (16 episodes)"
"$haic" eval --checkpoint "$tmp/$role" --actor "$role" --episodes 16 --physics nominal --json >"$tmp/$role/eval/${stem}_nominal_16.json"
if [ "$role" = student ]; then
  echo "== sim2sim (8 nominal episodes)"
  "$haic" sim2sim --policy "$tmp/student.haic" --task "$task" --episodes 8 --checkpoint "$tmp/student" --json >"$tmp/student_sim2sim.json"
fi
echo "== video"
"$haic" render --checkpoint "$tmp/$role" --physics randomized --seed 0 --seconds 6 \
  --width 256 --height 192 --fps 25 --out "$tmp/$role.gif"

# Replace the role's files in one step at the end: a failure above leaves the shipped model as it was.
mkdir -p "$out"
rm -rf "${out:?}/$role" "$out/$role".{json,onnx,haic,gif} "$out/${role}_sim2sim.json"
mv "$tmp/$role" "$out/$role"
for f in "$tmp/$role".{json,onnx,haic,gif} "$tmp/${role}_sim2sim.json"; do
  [ -f "$f" ] && mv "$f" "$out/"
done
# The JSONs name the shipped checkpoint (they were measured on the source or the staging copy,
# which evaluate bit for bit alike: crates/haic/tests/checkpoint_compact.rs).
shipped="$(ls "$out/$role"/checkpoints/ckpt_*.bin)"
for f in "$out/$role"/eval/*.json; do
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
d["checkpoint"] = sys.argv[2]
open(sys.argv[1], "w").write(json.dumps(d, separators=(",", ":")) + "\n")' "$f" "$shipped"
done
du -sh "$out"
ls -la "$out"
