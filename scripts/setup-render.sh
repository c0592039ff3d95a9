#!/usr/bin/env bash
# Installs what offscreen rendering needs, when missing: Mesa's EGL stack (libegl1, libegl-mesa0,
# libgl1-mesa-dri: software rendering through llvmpipe where there is no GPU) for `haic render`
# and `haic eval --video`, and ffmpeg (+ ffprobe) for MP4 / WebM. Never fails: without the
# packages (no apt-get, not root, no network) the render tests print "skipped" with the reason,
# and videos are written as GIFs when only ffmpeg is missing.
have_gl() { ls /usr/lib/*/libEGL.so.1 /usr/lib/*/libEGL_mesa.so.0 /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1; }
have_ff() { command -v ffmpeg >/dev/null 2>&1 && command -v ffprobe >/dev/null 2>&1; }
have_gl && have_ff && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "setup-render: no apt-get; install libegl1 libegl-mesa0 libgl1-mesa-dri ffmpeg yourself, or the render tests skip" >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
pkgs=(libegl1 libegl-mesa0 libgl1-mesa-dri ffmpeg)
apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1 \
  || { apt-get update >/dev/null 2>&1 && apt-get install -y --no-install-recommends "${pkgs[@]}" >/dev/null 2>&1; } \
  || true
have_gl || echo "setup-render: could not install Mesa's EGL stack (libegl1 libegl-mesa0 libgl1-mesa-dri); the render tests will skip" >&2
have_ff || echo "setup-render: could not install ffmpeg; videos fall back to GIF and the MP4 checks skip" >&2
exit 0
