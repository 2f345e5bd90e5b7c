#!/usr/bin/env bash
# The GPU figures: bench methods, bench rebuild and bench frames through EGL
# (a real GPU, NVIDIA or other, without a window), their CSVs in DIR
# (default gpu-bench/) with the driver's name. Builds strata first when
# build/strata is missing.
# Usage: scripts/gpu-bench.sh [DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-gpu-bench}
S=${STRATA:-build/strata}
if [[ ! -x $S ]]; then
  scripts/setup.sh
  cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build build -j"$(nproc)" --target strata
fi
mkdir -p "$out"
{ command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv; } \
  >"$out/gpu.txt" 2>/dev/null || echo "no nvidia-smi" >"$out/gpu.txt"
"$S" bench methods --backend egl --size 512 -o "$out"
"$S" bench rebuild --backend egl --size 1024,4096,8192 --radius 8,32,128 -o "$out"
"$S" bench frames --backend egl --map 1024,4096 --view 512,1024 -o "$out"
"$S" bench frames --backend egl --map 4096 --view 1024 --surface columns -o "$out/columns"
echo "wrote $out/: methods.csv, rebuild.csv, frames.csv, columns/frames.csv, gpu.txt"
