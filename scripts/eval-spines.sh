#!/bin/bash
# Suggested spines against the hand-marked ones on the whole real sheets at full resolution
# (issue 12). Runs only where ../shared holds the real data; prints H/L per stroke and writes
# overlays to OUT (default build-eval-spines/).
#   scripts/eval-spines.sh [BUILD_DIR] [OUT]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
sheets="$root/../shared/data/real/sheets"
if [ ! -f "$sheets/flatbrush-ink-400dpi.jpg" ]; then
  echo "eval-spines: $sheets not found (the real data is not in a user's clone); nothing to do"
  exit 0
fi
build=${1:-$root/build}
out=${2:-$root/build-eval-spines}
cmake --build "$build" --target real_strokes_eval
"$build/tests/annotate/real_strokes_eval" "$root/tests/data/real-strokes" --sheets "$sheets" --out "$out"
echo "overlays in $out"
