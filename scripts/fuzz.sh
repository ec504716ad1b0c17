#!/usr/bin/env bash
# make fuzz (issue 18): builds the libFuzzer programs of tests/fuzz with clang (ASan + UBSan,
# every library they reach instrumented), then runs each target for SECONDS on a working copy
# of the committed corpus plus the seeds this build makes. Fails when a target crashes, leaks,
# hangs (-timeout) or runs out of memory (-rss_limit_mb); the input that did it is kept under
# BUILD/fuzz-findings/ (copy it into tests/fuzz/corpus/TARGET/ with the fix).
#   scripts/fuzz.sh BUILD SECONDS [TARGET...]
set -euo pipefail
BUILD="${1:-build-fuzz}" SECONDS_EACH="${2:-60}"
shift 2 || true
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(script_json svg_path derived_json cache_entry library_file record_json image_header)
# Clang 16 (Debian 12's clang-16): clang 14 cannot capture structured bindings (C++20), which the code does.
CXX_FUZZ="${CXX_FUZZ:-clang++-16}" CC_FUZZ="${CC_FUZZ:-clang-16}"
command -v "$CXX_FUZZ" >/dev/null || { echo "fuzz: $CXX_FUZZ is missing (scripts/install-deps.sh installs clang-16)" >&2; exit 2; }
SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [ ! -f "$BUILD/build.ninja" ]; then
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER="$CC_FUZZ" -DCMAKE_CXX_COMPILER="$CXX_FUZZ" \
    -DCMAKE_C_FLAGS="$SAN" -DCMAKE_CXX_FLAGS="$SAN" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DREALBRUSH_FUZZ=ON
fi
programs=()
for t in "${TARGETS[@]}"; do programs+=("fuzz_$t"); done
cmake --build "$BUILD" -j "${JOBS:-$(nproc)}" --target fuzz_make_seeds "${programs[@]}"
FUZZ="$BUILD/tests/fuzz"
"$FUZZ/fuzz_make_seeds" "$FUZZ/seeds" >/dev/null
mkdir -p "$BUILD/fuzz-findings" "$BUILD/fuzz-logs"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
failed=()
printf '%-14s %10s %10s %8s %6s %s\n' target execs execs/s seconds cov result
for t in "${TARGETS[@]}"; do
  work="$BUILD/fuzz-corpus/$t"
  mkdir -p "$work"
  cp -n "$ROOT/tests/fuzz/corpus/$t"/* "$work"/ 2>/dev/null || true
  [ -d "$FUZZ/seeds/$t" ] && cp -n "$FUZZ/seeds/$t"/* "$work"/ 2>/dev/null || true
  log="$BUILD/fuzz-logs/$t.log"
  start=$(date +%s)
  rc=0
  "$FUZZ/fuzz_$t" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -max_len=131072 \
    -print_final_stats=1 -artifact_prefix="$BUILD/fuzz-findings/$t-" "$work" > "$log" 2>&1 || rc=$?
  secs=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(( secs > 0 ? ${execs:-0} / secs : 0 ))
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo "?")
  if [ $rc -eq 0 ]; then result=ok; else result="FAILED (rc $rc, see $log)"; failed+=("$t"); fi
  printf '%-14s %10s %10s %8s %6s %s\n' "$t" "${execs:-0}" "$rate" "$secs" "$cov" "$result"
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${failed[*]} failed; inputs in $BUILD/fuzz-findings/" >&2
  exit 1
fi
echo "fuzz: ${#TARGETS[@]} targets, ${SECONDS_EACH} s each, no crash"
