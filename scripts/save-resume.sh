#!/usr/bin/env bash
# Saves an unfinished run's resume point into resume/<name>/, to commit, so that a later session on
# another machine can continue it (run folders live outside the work tree and do not survive the
# machine; the brief: "commit what a resume on a new machine needs").
#
#   bash scripts/save-resume.sh RUN [NAME]     # NAME defaults to RUN's folder name
#
# Writes $RESUME_ROOT/NAME/ (RESUME_ROOT defaults to the checkout's resume/): the run's newest checkpoint in compact form (`haic checkpoint compact`:
# networks, normalizers, counters and learning rate; no Adam moments, no env states) with its
# config.toml, curves.png and log.csv (thinned to at most 2000 rows: scripts/thin-log.py), and
# where the run has one its best/ (the best checkpoint, compact, and record.json, so the resumed run
# keeps choosing against it). A shipped model (scripts/ship-model.sh) is a resume point too; this
# is for runs that do not ship. The old folder is replaced only at the end, once everything above
# has succeeded. Continue with:
#
#   cp -r resume/NAME DIR && haic train --resume DIR --override env_state=fresh --minutes M
#
# (fresh episodes and fresh Adam moments at the saved learning rate; DIR outside the work tree).
set -euo pipefail
[ $# -ge 1 ] && [ $# -le 2 ] || { echo "usage: $0 RUN [NAME]" >&2; exit 2; }
[ -d "$1" ] || { echo "$0: $1: not a folder (expected a run folder)" >&2; exit 2; }
run="$(cd "$1" && pwd)"
name=${2:-$(basename "$run")}
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=${RESUME_ROOT:-resume}
haic="${HAIC:-./target/release/haic}"
[ -x "$haic" ] || { echo "$0: $haic is missing: cargo build --release -p haic" >&2; exit 2; }
case "$name" in "" | . | .. | */*) echo "$0: NAME must be a plain folder name, not '$name'" >&2; exit 2 ;; esac
if [ ! -d "$run/checkpoints" ] || [ ! -f "$run/config.toml" ] || [ ! -f "$run/log.csv" ]; then
  echo "$0: $run: expected a run folder (checkpoints/, config.toml and log.csv)" >&2
  exit 2
fi
tmp="$(mktemp -d "${TMPDIR:-/tmp}/resume_${name}.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
"$haic" checkpoint compact --checkpoint "$run" --out "$tmp/$name" >/dev/null
python3 scripts/thin-log.py "$tmp/$name/log.csv"
best="$(ls "$run"/best/ckpt_*.bin 2>/dev/null | tail -n 1 || true)"
if [ -n "$best" ] && [ -f "$run/best/record.json" ]; then
  "$haic" checkpoint compact --checkpoint "$best" --out "$tmp/best_stage" >/dev/null
  mkdir -p "$tmp/$name/best"
  mv "$tmp"/best_stage/checkpoints/ckpt_* "$tmp/$name/best/"
  cp "$run/best/record.json" "$tmp/$name/best/"
fi
mkdir -p "$root"
rm -rf "${root:?}/${name:?}"
mv "$tmp/$name" "$root/$name"
saved="$root/$name"
newest="$(basename "$(ls "$saved"/checkpoints/ckpt_*.bin)" .bin)"
echo "$saved: $newest$([ -d "$saved/best" ] && echo ", best/ $(basename "$(ls "$saved"/best/ckpt_*.bin)" .bin)") ($(du -sh "$saved" | cut -f1))"
echo "continue: cp -r $saved DIR && haic train --resume DIR --override env_state=fresh --minutes M"
