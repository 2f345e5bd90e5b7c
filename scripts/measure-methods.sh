#!/usr/bin/env bash
# Mean iterations per ray and agreement with the exact walk, for every method,
# on the seams, thin and arches scenes, at a steep and a grazing direction.
# Usage: scripts/measure-methods.sh [path/to/strata] [SIZE] [GRID]
set -euo pipefail
S=${1:-build/strata}
size=${2:-256x256}
grid=${3:-256x256}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '%-7s %-8s %-22s %10s %9s %9s %11s\n' scene dir method iters/ray max agree% see-through
for scene in seams thin arches; do
  "$S" new --scene "$scene" --size "$size" -o "$tmp/$scene.exr" >/dev/null
  for d in steep:0.8,0.6,-0.5 grazing:0.8,0.6,-0.005; do
    name=${d%%:*} vec=${d#*:}
    for m in maxmin maxmin-paper maxmin-naive "relief --linear 16 --binary 6" \
             "relief --linear 64 --binary 8"; do
      out=$("$S" trace "$tmp/$scene.exr" --dir "$vec" --grid "$grid" --method $m --compare \
              -o "$tmp/hits.exr")
      mean=$(sed -n 's/.*mean \([0-9.]*\) iterations.*/\1/p' <<<"$out")
      max=$(sed -n 's/.*, max \([0-9]*\),.*/\1/p' <<<"$out")
      agree=$(sed -n 's/.*against exact: \([0-9.]*\)% agree.*/\1/p' <<<"$out")
      st=$(sed -n 's/.*see-through \([0-9]*\),.*/\1/p' <<<"$out")
      label=$(sed 's/relief --linear \([0-9]*\) --binary \([0-9]*\)/relief N=\1 K=\2/' <<<"$m")
      printf '%-7s %-8s %-22s %10s %9s %9s %11s\n' "$scene" "$name" "$label" "$mean" "$max" "$agree" "$st"
    done
  done
done
