#!/usr/bin/env bash
# The main job on the bundled sample media: make the sample photos, import them with their
# spines into a library, extract exemplars, paint a picture, and show what the library holds.
set -euo pipefail
build=${1:-build}
out=${2:-out/demo}
mkdir -p "$out"
samples="$out/samples"
library="$out/samples.rblib"

step() { printf '\n== %s\n' "$*"; }

step "Making sample media (seeded, deterministic) in $samples"
"$build/samples/rb-samples" make --out "$samples"

step "Importing photos, spines and regions into $library"
rm -f "$library" "$library-wal" "$library-shm"
"$build/samples/rb-samples" load --samples "$samples" --library "$library"

step "Extracting exemplars"
"$build/annotate/rb-annotate" extract "$library"

step "Library contents"
"$build/db/rb-media" list "$library"

step "Painting runtime/scripts/demo.json"
"$build/runtime/rb-paint" runtime/scripts/demo.json --library "$library" -o "$out/painting.png" --trace "$out/painting-trace.json"
echo "painting: $(realpath "$out/painting.png")"

step "Painting runtime/scripts/layers.json (glazing, covering, smearing)"
"$build/runtime/rb-paint" runtime/scripts/layers.json --library "$library" -o "$out/layers.png"
echo "layers: $(realpath "$out/layers.png")"
