#!/usr/bin/env bash
# strata bench --quick writes every CSV and chart, with rows that make sense.
set -u
S=${1:?usage: test_bench_quick.sh path/to/strata}
T=$(mktemp -d /tmp/strata-bench-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0
failed=0
check() { if eval "$1"; then pass=$((pass + 1)); else echo "FAIL: $1"; failed=$((failed + 1)); fi; }
check '"$S" bench --quick -o "$T" >"$T/out.txt" 2>"$T/err.txt"'
for f in accuracy summary elevation rebuild frames; do
    check "[[ -s $T/$f.csv ]]"
done
for c in error_vs_iterations_el1 error_vs_iterations_el10 error_vs_iterations_el45 \
         error_vs_ms_el1 error_vs_elevation rebuild_vs_area frame_vs_map; do
    check "[[ \$(stat -c %s $T/$c.png) -gt 5000 && -s $T/$c.svg ]]"
done
# 3 scenes x 3 elevations x (3 pyramid methods + 3 relief settings)
check "[[ \$(wc -l <$T/accuracy.csv) -eq 55 ]]"
# the exact methods never see through or cover sky; the naive one and relief do somewhere
check "awk -F, '\$4 ~ /^maxmin(-paper)?\$/ && (\$7 > 0 || \$8 > 0) { exit 1 }' $T/accuracy.csv"
check "awk -F, '\$4 == \"maxmin-naive\" && \$7 > 0 { f = 1 } END { exit !f }' $T/accuracy.csv"
check "awk -F, '\$4 ~ /^relief/ && \$7 > 1 { f = 1 } END { exit !f }' $T/accuracy.csv"
echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
