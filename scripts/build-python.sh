#!/usr/bin/env bash
# Builds the `haic` Python wheel (PyO3 extension crates/python + python/haic) with maturin into
# dist/, and installs it into the current Python (or the one in $PYTHON). MuJoCo's library is
# unpacked by scripts/setup-mujoco.sh; `--auditwheel repair` copies it into the wheel (haic.libs/),
# so the installed package does not depend on this checkout.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PYTHON="${PYTHON:-python3}"
bash scripts/setup-mujoco.sh
"$PYTHON" -m pip install --quiet --disable-pip-version-check "maturin>=1.5,<2" patchelf
# maturin calls `patchelf` by name: put the folder pip installed it into (the venv's bin/, which
# is not on PATH when the venv is not activated) in front, so no system patchelf is needed.
PATH="$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_path("scripts"))'):$PATH"
export PATH
export MUJOCO_DYNAMIC_LINK_DIR="$PWD/third_party/mujoco-3.17.0/lib"
export LD_LIBRARY_PATH="$MUJOCO_DYNAMIC_LINK_DIR${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
# Share the workspace's build folder: the env crates are built once for both.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
rm -rf dist
# `--auditwheel repair` patches the extension's NEEDED entry (libmujoco → its hashed copy) in
# place, and target/maturin/lib_native.so is a hard link to cargo's own artifact; a second build
# with nothing changed would hand repair that patched file, which it then cannot resolve. Remove
# both so cargo links a fresh one (measured: a re-run of test.sh in one checkout failed here).
rm -f "$CARGO_TARGET_DIR/maturin/lib_native.so" "$CARGO_TARGET_DIR/release/deps/lib_native.so"
"$PYTHON" -m maturin build --release --interpreter "$PYTHON" --out dist --auditwheel repair "$@"
# Replace an installed haic with this build (--no-deps: leave an installed numpy as it is), then
# install what the wheel declares and is missing (numpy), so `import haic` works in a fresh venv.
"$PYTHON" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps dist/haic-*.whl
"$PYTHON" -m pip install --quiet --disable-pip-version-check dist/haic-*.whl
echo "installed $(ls dist/haic-*.whl)"
