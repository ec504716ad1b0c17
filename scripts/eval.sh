#!/usr/bin/env bash
# make eval: rb-eval's realism study and coverage report on the sample library, and on the
# real dev data (a library built from the scanned flat-brush ink sheet, the tablet pen paths)
# when ../shared is present. Writes Markdown + PNGs under out/eval/. eval/README.md.
set -euo pipefail
build=${1:-build}
out=${2:-out/eval}
demo=${3:-out/demo}
shared=${REALBRUSH_SHARED:-../shared/data/real}
rbeval="$build/eval/rb-eval"
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -q . && echo "+uncommitted" || true)
step() { printf '\n== %s\n' "$*"; }

library="$demo/samples.rblib"
if [ ! -f "$library" ]; then
  step "No $library yet: making the sample library (make demo's first steps)"
  mkdir -p "$demo"
  "$build/samples/rb-samples" make --out "$demo/samples"
  rm -f "$library" "$library-wal" "$library-shm"
  "$build/samples/rb-samples" load --samples "$demo/samples" --library "$library"
  "$build/annotate/rb-annotate" extract "$library"
fi
mkdir -p "$out/samples"

step "Realism study on the sample media ($library): single strokes, smear and smudge pairs"
"$rbeval" realism "$library" -o "$out/samples" --title "Sample media (\`$library\`), commit $commit$dirty"

step "Coverage of the sample media against runtime/scripts/demo.json"
paths=(--paths runtime/scripts/demo.json)
if [ -d "$shared/paths" ]; then
  for f in "$shared"/paths/*.cyn; do paths+=(--paths "$f"); done
fi
"$rbeval" coverage "$library" "${paths[@]}" -o "$out/samples" --title "Sample media, commit $commit$dirty"

if [ -d "$shared/sheets" ]; then
  step "Real dev data: a library from $shared/sheets/flatbrush-ink-400dpi.jpg"
  real="$out/real/flatbrush.rblib"
  mkdir -p "$out/real"
  if [ ! -f "$real" ]; then
    tmp="$real.tmp"
    rm -f "$tmp" "$tmp-wal" "$tmp-shm"
    "$build/db/rb-media" create "$tmp"
    "$build/capture/rb-capture" import "$shared/sheets/flatbrush-ink-400dpi.jpg" --library "$tmp" --medium ink -q
    "$build/capture/rb-capture" split --library "$tmp" --capture 1 --role shape
    "$build/annotate/rb-annotate" extract "$tmp" || echo "(some exemplars failed to extract; the others are used)"
    mv "$tmp" "$real"
  fi
  # A guide of each target's 6 nearest real strokes by shape (16 very different strokes
  # make too wide a guide: eval/README.md).
  "$rbeval" realism "$real" --guide-pool 6 --guide 5 -o "$out/real" --title "Real flat-brush ink scans (\`flatbrush-ink-400dpi.jpg\`), commit $commit$dirty"
  if [ -d "$shared/paths" ]; then
    cyn=()
    for f in "$shared"/paths/*.cyn; do cyn+=(--paths "$f"); done
    "$rbeval" coverage "$real" "${cyn[@]}" --canvas 3000 -o "$out/real" --title "Real ink scans vs tablet paths, commit $commit$dirty"
  fi
fi
echo
echo "reports: $out/samples/realism.md $out/samples/coverage-*.md${real:+ $out/real/realism.md}"
