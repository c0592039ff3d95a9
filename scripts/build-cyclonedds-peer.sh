#!/usr/bin/env bash
# Builds hg_peer, the CycloneDDS side of the interop test (crates/haic/tests/cyclonedds_interop.rs),
# from crates/haic/tests/cyclonedds/{unitree_hg.idl, hg_peer.c} into OUT_DIR (default
# target/cyclonedds-peer). Needs Debian's cyclonedds-dev and cyclonedds-tools (idlc) and a C
# compiler; exits 3 with the reason on stderr when one is missing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$root/target/cyclonedds-peer}"
src="$root/crates/haic/tests/cyclonedds"
command -v idlc >/dev/null || { echo "idlc not found (apt-get install cyclonedds-tools)" >&2; exit 3; }
command -v cc >/dev/null || { echo "no C compiler (cc) found" >&2; exit 3; }
[ -f /usr/include/dds/dds.h ] || { echo "CycloneDDS headers not found (apt-get install cyclonedds-dev)" >&2; exit 3; }
mkdir -p "$out"
tmp="$(mktemp -d "$out/.build.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && idlc "$src/unitree_hg.idl")
cc -O2 -Wall -Wextra -std=c11 -D_POSIX_C_SOURCE=200809L -I"$tmp" -o "$tmp/hg_peer" "$src/hg_peer.c" "$tmp/unitree_hg.c" -lddsc
"$tmp/hg_peer" selftest >/dev/null || { echo "hg_peer selftest: CRC of the zero messages differs from the SDK's" >&2; exit 1; }
mv -f "$tmp/hg_peer" "$out/hg_peer"
echo "$out/hg_peer"
