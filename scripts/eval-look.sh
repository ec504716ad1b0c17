#!/usr/bin/env bash
# Issue 11's measures on real data, when ../shared is present: builds a library from the
# real flat-brush ink scan (import, split, extract), then paints the test strokes and replays
# the real tablet pen paths with it and with the sample library. Writes out/eval-look/.
set -euo pipefail
build=${1:-build}
out=${2:-out/eval-look}
real=${REALBRUSH_REAL_DATA:-../shared/data/real}
mkdir -p "$out"
paths=()
for p in "$real"/paths/*.cyn; do [ -f "$p" ] && paths+=(--paths "$p"); done
if [ -f out/demo/samples.rblib ]; then
  for m in oil watercolor charcoal; do
    "$build/tests/runtime/synthesis/rb-look-eval" out/demo/samples.rblib "$m" "${paths[@]}" --out "$out"
  done
else
  echo "[eval-look] no out/demo/samples.rblib (run make demo first): sample media skipped"
fi
sheet="$real/sheets/flatbrush-ink-400dpi.jpg"
if [ ! -f "$sheet" ]; then
  echo "[eval-look] $sheet not found: real-scan library skipped"
  exit 0
fi
lib="$out/ink.rblib"
rm -f "$lib" "$lib-wal" "$lib-shm"
"$build/db/rb-media" create "$lib" >/dev/null
"$build/capture/rb-capture" import "$sheet" --library "$lib" --medium ink
"$build/capture/rb-capture" split --library "$lib" --capture 1 --role shape --overview "$out/ink-split.png"
"$build/annotate/rb-annotate" extract "$lib" || true  # suspect or failed exemplars are not painted
"$build/tests/runtime/synthesis/rb-look-eval" "$lib" ink "${paths[@]}" --out "$out"
