#!/usr/bin/env bash
# Fetches MuJoCo 3.17.0's shared library from the PyPI wheel (the only registry this project may
# reach) and lays it out the way mujoco-rs 7.0.0's build script expects:
#   third_party/mujoco-3.17.0/lib/libmujoco.so.3.17.0  (+ the libmujoco.so link mujoco-rs requires)
#   third_party/mujoco-3.17.0/include/mujoco/*.h
# Idempotent: does nothing when the library is already there.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/third_party/mujoco-3.17.0"
lib="$dest/lib/libmujoco.so.3.17.0"
if [[ -f "$lib" && -L "$dest/lib/libmujoco.so" ]]; then
  exit 0
fi
echo "setup-mujoco: fetching mujoco==3.17.0 wheel from PyPI" >&2
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m pip download --quiet --no-deps --only-binary=:all: \
  --python-version 3.11 --implementation cp --platform manylinux_2_28_x86_64 \
  mujoco==3.17.0 -d "$tmp"
whl="$(ls "$tmp"/mujoco-3.17.0-*.whl)"
python3 - "$whl" "$tmp/x" <<'PY'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    names = [n for n in z.namelist() if n == "mujoco/libmujoco.so.3.17.0" or n.startswith("mujoco/include/")]
    z.extractall(sys.argv[2], names)
PY
mkdir -p "$dest/lib" "$dest/include"
cp "$tmp/x/mujoco/libmujoco.so.3.17.0" "$dest/lib/"
rm -rf "$dest/include/mujoco"
cp -r "$tmp/x/mujoco/include/mujoco" "$dest/include/"
ln -sf libmujoco.so.3.17.0 "$dest/lib/libmujoco.so"
echo "setup-mujoco: installed $lib" >&2
