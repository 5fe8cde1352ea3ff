#!/usr/bin/env bash
# Install the Debian packages the rig needs beyond Python: Mesa's EGL for offscreen
# MuJoCo rendering on machines without a GPU, and chromium (headless, SwiftShader WebGL)
# for the real-viewer test of the Foxglove logs. Does nothing when they are present.
set -u
pkgs=(libegl1 libegl-mesa0 libopengl0 libgl1-mesa-dri chromium)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "system-deps: no apt-get; install ${missing[*]} (Mesa EGL, chromium) by hand for offscreen rendering and the viewer test" >&2
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "system-deps: installing ${missing[*]}"
$SUDO apt-get update -qq >/dev/null && \
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
  || echo "system-deps: could not install ${missing[*]}; offscreen rendering or the viewer test will be unavailable" >&2
exit 0
