#!/usr/bin/env bash
# Builds the libFuzzer targets with clang-14 (ASan + UBSan) into build-fuzz/ and runs each for
# SECONDS seconds (default 60) on its corpus. New inputs go to build-fuzz/corpus/<target>/ (copy
# the useful ones to fuzz/corpus/<target>/); a crash is written to fuzz/findings/<target>/ and the
# script goes on with the next target. The last line per target is libFuzzer's summary (execs,
# coverage). Needs Debian's clang-14 and libclang-rt-14-dev (scripts/setup.sh installs them).
# TARGETS="map_json scenario" runs only those.
set -uo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}
ALL="map_json map_drp scenario weights replay wire_messages server_config http_request"
TARGETS=${TARGETS:-$ALL}
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSKYLANE_FUZZ=ON -DSKYLANE_BUILD_TESTS=OFF -DSKYLANE_BUILD_BENCHMARKS=OFF || exit 1
fi
build=()
for t in $TARGETS; do build+=("fuzz_$t"); done
cmake --build "$BUILD_DIR" -j "$(nproc)" --target "${build[@]}" || exit 1
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
status=0
for t in $TARGETS; do
  work="$BUILD_DIR/corpus/$t"
  mkdir -p "$work" "fuzz/findings/$t"
  echo "== $t: ${SECONDS_PER_TARGET} s"
  # -rss_limit_mb: an input that makes a reader allocate ~1 GiB is a finding, not a pass.
  "$BUILD_DIR/bin/fuzz_$t" "$work" "fuzz/corpus/$t" -max_total_time="$SECONDS_PER_TARGET" \
    -rss_limit_mb=1024 -malloc_limit_mb=512 -max_len=262144 -timeout=10 \
    -artifact_prefix="fuzz/findings/$t/" -print_final_stats=1 2>"$BUILD_DIR/$t.log" || status=1
  grep -E "^(#[0-9]+ *DONE|stat::number_of_executed_units|stat::peak_rss_mb)|cov:" \
    "$BUILD_DIR/$t.log" | tail -4
  ls "fuzz/findings/$t" 2>/dev/null | sed "s|^|   finding: fuzz/findings/$t/|"
done
exit $status
