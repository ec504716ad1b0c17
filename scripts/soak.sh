#!/usr/bin/env bash
# kill -9 soak (issue 18): ITERATIONS random kills during rb-capture import --role and during
# rb-annotate extract, each followed by rb-media check (must pass), a rerun to completion and a
# count (every photo once, each with its exemplar, every exemplar extracted or failed, as a
# clean run makes them). Prints a summary line; exit 1 on the first broken invariant.
#   scripts/soak.sh ITERATIONS RB_CAPTURE RB_ANNOTATE RB_MEDIA [RB_PAINT]
set -euo pipefail
N="$1" CAP="$(realpath "$2")" ANN="$(realpath "$3")" MEDIA="$(realpath "$4")"
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL (iteration $i): $*" >&2; cp -r "$W" "${TMPDIR:-/tmp}/soak-failure-$$" 2>/dev/null || true; exit 1; }
mkdir -p photos
for k in 0 1 2 3 4 5; do
  convert -size 360x200 xc:'#f2eee4' -fill '#2a2530' -stroke '#2a2530' -strokewidth $((12 + k * 2)) \
    -draw "path 'M 40,$((100 + k * 4)) C 120,40 220,160 320,$((90 + k * 3))'" -blur 0x1.2 photos/s$k.png
done
NPHOTOS=6
IMPORT=("$CAP" import photos --library lib.rblib --medium ink --role shape -q)
EXTRACT=("$ANN" extract lib.rblib)
import() { "${IMPORT[@]}"; }
extract() { "${EXTRACT[@]}"; }
q() { sqlite3 -cmd ".timeout 5000" lib.rblib "$1"; }
ms() { date +%s%3N; }
# Clean durations set the window the kills fall in.
t0=$(ms); import >/dev/null 2>&1; t1=$(ms); extract >/dev/null 2>&1 || true; t2=$(ms)
clean_extract=$(q "SELECT group_concat(name || ':' || state, ',') FROM (SELECT name, state FROM exemplars ORDER BY name)")
IMPORT_MS=$((t1 - t0)) EXTRACT_MS=$((t2 - t1))
echo "soak: clean import ${IMPORT_MS} ms, extract ${EXTRACT_MS} ms; ${N} kills"
killed_import=0 killed_extract=0 finished=0
RANDOM=42
killrun() {  # killrun WINDOW_MS PROGRAM ARGS...: runs it (no subshell between), kill -9 at a random moment in the window
  local window=$1; shift
  "$@" >/dev/null 2>&1 & local pid=$!
  local wait_ms=$(( (RANDOM * 32768 + RANDOM) % (window + 1) ))
  sleep "$(printf '%d.%03d' $((wait_ms / 1000)) $((wait_ms % 1000)))"
  if kill -9 "$pid" 2>/dev/null; then wait "$pid" 2>/dev/null || true; return 0; fi
  wait "$pid" 2>/dev/null || true; return 1
}
for ((i = 1; i <= N; i++)); do
  if (( i % 2 )); then
    # Kill an import into a fresh library (half the time) or one holding part of the photos.
    if (( RANDOM % 2 )); then rm -f lib.rblib lib.rblib-wal lib.rblib-shm lib.rblib.creating-*; fi
    if killrun "$IMPORT_MS" "${IMPORT[@]}"; then killed_import=$((killed_import + 1)); else finished=$((finished + 1)); fi
    if [ -f lib.rblib ]; then
      "$MEDIA" check lib.rblib > check.txt 2>&1 || fail "check after a killed import: $(cat check.txt)"
    fi
    import > rerun.txt 2>&1 || fail "rerun of the import: $(cat rerun.txt)"
    [ "$(q 'SELECT count(*) FROM captures')" -eq $NPHOTOS ] || fail "captures after rerun"
    [ "$(q 'SELECT count(*) FROM exemplars')" -eq $NPHOTOS ] || fail "exemplars after rerun"
  else
    if killrun "$EXTRACT_MS" "${EXTRACT[@]}"; then killed_extract=$((killed_extract + 1)); else finished=$((finished + 1)); fi
    "$MEDIA" check lib.rblib > check.txt 2>&1 || fail "check after a killed extraction: $(cat check.txt)"
    extract > rerun.txt 2>&1 || true
    got=$(q "SELECT group_concat(name || ':' || state, ',') FROM (SELECT name, state FROM exemplars ORDER BY name)")
    [ "$got" = "$clean_extract" ] || fail "after the rerun: $got, a clean run: $clean_extract"
  fi
  [ -z "$(ls | grep -E 'creating-|\.tmp' || true)" ] || fail "left-over files: $(ls)"
  (( i % 50 == 0 )) && echo "soak: $i/$N"
done
echo "soak: $N iterations: $killed_import imports and $killed_extract extractions killed, $finished finished before the kill; every check passed, every rerun complete"
