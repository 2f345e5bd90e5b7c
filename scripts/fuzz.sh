#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a
# bounded time on a copy of its seed corpus. A crash fails the run and leaves
# the input in build-fuzz/artifacts/TARGET/: add it to tests/fuzz/regress/TARGET/,
# where the normal test suite replays it from then on.
# Usage: scripts/fuzz.sh [SECONDS per target, default 60]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${FUZZ_SECONDS:-60}}
CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTRATA_FUZZ=ON >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_exr fuzz_image fuzz_import fuzz_script fuzz_preset fuzz_args fuzz_cli
status=0
for t in exr image import script preset args cli; do
  work=$(mktemp -d)
  cp tests/fuzz/corpus/$t/* "$work"/
  mkdir -p build-fuzz/artifacts/$t
  echo "fuzz_$t: $seconds s"
  # Mesa and OpenEXR allocate freely at exit; leaks are the sanitized suite's job
  if ! ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
       build-fuzz/tests/fuzz_$t "$work" -max_total_time="$seconds" -rss_limit_mb=4096 \
       -timeout=20 -artifact_prefix=build-fuzz/artifacts/$t/ -print_final_stats=1 \
       $([[ $t == cli ]] && echo -close_fd_mask=3) \
       >build-fuzz/fuzz_$t.log 2>&1; then
    echo "fuzz_$t FAILED: see build-fuzz/fuzz_$t.log and build-fuzz/artifacts/$t/"
    tail -n 30 build-fuzz/fuzz_$t.log
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" build-fuzz/fuzz_$t.log || true
  fi
  rm -rf "$work"
done
exit $status
