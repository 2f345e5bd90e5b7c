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
         error_vs_iterations_columns_el10 error_vs_ms_el1 error_vs_ms_columns_el1 \
         error_vs_elevation smooth_vs_columns rebuild_vs_area frame_vs_map; do
    check "[[ \$(stat -c %s $T/$c.png) -gt 5000 && -s $T/$c.svg ]]"
done
# 2 surface models x 3 scenes x 3 elevations x (3 pyramid methods + 3 relief settings)
check "[[ \$(wc -l <$T/accuracy.csv) -eq 109 ]]"
# the exact methods never see through or cover sky, on either model; the naive
# one and relief do somewhere
check "awk -F, '\$5 ~ /^maxmin(-paper)?\$/ && (\$8 > 0 || \$9 > 0) { exit 1 }' $T/accuracy.csv"
check "awk -F, '\$5 == \"maxmin-naive\" && \$8 > 0 { f = 1 } END { exit !f }' $T/accuracy.csv"
check "awk -F, '\$5 ~ /^relief/ && \$8 > 1 { f = 1 } END { exit !f }' $T/accuracy.csv"
check "awk -F, '\$1 == \"smooth\" { s = 1 } \$1 == \"columns\" { c = 1 } END { exit !(s && c) }' $T/accuracy.csv"
# bench views: a row per scene, view, surface model and method, and the
# default scene over two sizes; the exact methods agree with the reference
# on the camera rays, rising ones too, and never see through or stop at
# the cap
check "[[ \$(wc -l <$T/views.csv) -eq 501 && \$(wc -l <$T/views_scale.csv) -eq 25 ]]"
check "[[ \$(cut -d, -f5 $T/views.csv | sort -u | wc -l) -eq 11 ]]"
check "awk -F, 'NR > 1 && \$4 ~ /^maxmin(-paper)?\$/ && (\$15 < 99.9 || (\$16 > 0 && \$17 < 99.9) || \$18 > 0 || \$20 > 0 || \$13 > 0) { exit 1 }' $T/views.csv"
check "awk -F, 'NR > 1 && \$16 > 0 { f = 1 } END { exit !f }' $T/views.csv"
check "awk -F, 'NR > 1 && (\$7 <= 0 || \$8 <= 0 || \$12 < \$8) { exit 1 }' $T/views.csv"
for c in views_cost views_scale; do
    check "[[ \$(stat -c %s $T/$c.png) -gt 5000 && -s $T/$c.svg ]]"
done
# bench scale: a row per size, kind and command, a compression table, a chart
check 'env -u DISPLAY "$S" bench scale --size 64,96 -o "$T/scale" >"$T/scale.txt" 2>&1'
check 'grep -q "no DISPLAY: the editor is not measured" "$T/scale.txt"'
check "[[ \$(wc -l <$T/scale/scale.csv) -eq 25 ]]"
check "[[ \$(cut -d, -f2 $T/scale/scale.csv | sort -u | tr '\\n' ' ') == '1 2 4 layers ' ]]"
check "awk -F, 'NR > 1 && (\$4 <= 0 || \$5 <= 0) { exit 1 }' $T/scale/scale.csv"
check "[[ \$(cut -d, -f3 $T/scale/scale.csv | sort -u | tr '\\n' ' ') == 'command decode-1-thread info render sculpt ' ]]"
check "[[ \$(wc -l <$T/scale/compression.csv) -eq 6 ]]"
check "[[ \$(stat -c %s $T/scale/scale.png) -gt 5000 && -s $T/scale/scale.svg ]]"
check "[[ ! -e $T/scale/scale-map.exr ]]"
echo "$pass passed, $failed failed"
[[ $failed -eq 0 ]]
