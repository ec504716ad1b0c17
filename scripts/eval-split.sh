#!/usr/bin/env bash
# Scores `rb-capture split` on the whole real sheets (../shared/data/real/sheets) against the
# strokes marked by hand in tests/data/real/split-truth-sheets.json: one exemplar per stroke,
# each stroke's whole ink inside its exemplar's mask, no other stroke's ink, nothing else taken.
# Not part of `make test` (a user's clone has no ../shared); skips with a message without it.
#   scripts/eval-split.sh [BUILD_DIR] [OUT_DIR]     (overviews written to OUT_DIR)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
out=${2:-$here/out/eval-split}
sheets=$here/../shared/data/real/sheets
if [[ ! -d $sheets ]]; then
  echo "eval-split: $sheets not found (the real development data); nothing to evaluate"
  exit 0
fi
cmake --build "$build" --target split_eval
mkdir -p "$out"
"$build/tests/capture/split_eval" "$here/tests/data/real/split-truth-sheets.json" "$sheets" "$out"
echo "eval-split: overviews in $out"
