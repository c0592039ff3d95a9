#!/usr/bin/env bash
# Installs Debian's CycloneDDS 0.10.2 (cyclonedds-dev: the C library and headers; cyclonedds-tools:
# idlc) for the CycloneDDS interop test, when missing. Never fails: without the packages (no
# apt-get, not root, no network) that test prints SKIPPED with the reason.
have() { command -v idlc >/dev/null 2>&1 && [ -f /usr/include/dds/dds.h ]; }
have && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "setup-cyclonedds: no apt-get; the CycloneDDS interop test will skip" >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
pkgs=(cyclonedds-dev cyclonedds-tools)
apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1 \
  || { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1; } \
  || true
have || echo "setup-cyclonedds: could not install ${pkgs[*]}; the CycloneDDS interop test will skip" >&2
exit 0
