#!/usr/bin/env bash
# Installs every Debian 12 package strata needs to build, test, and (in later
# stages) run its GPU, editor and benchmark parts. Safe to run again.
set -euo pipefail
packages=(
  build-essential cmake pkg-config git
  libopenexr-dev libpng-dev libtiff-dev libstb-dev  # files: OpenEXRCore, libpng, libtiff, stb
  libcmocka-dev                            # tests
  libglfw3-dev libosmesa6-dev libegl-dev libgl-dev libgles-dev python3-glad  # GL
  xvfb xauth xdotool libx11-dev            # editor tests: a virtual display, real key presses, drops
  apitrace glslang-tools                   # tests: GL calls per frame, strict GLSL
  godot3                                   # tests: the Godot export in the real engine
  gnuplot-nox                              # benchmark charts
  clang libclang-rt-14-dev                 # fuzzers and sanitizers
  clang-format                             # the format check (scripts/check-format.sh)
)
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
