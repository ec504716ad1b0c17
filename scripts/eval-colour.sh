#!/usr/bin/env bash
# Issue 14's full-colour exemplars, looked at: the glitter and two-tone sample media and, when
# ../shared is present, the real ochre oil photo, each painted in other colours with the
# lightness-only model (L) and with full colour. Writes out/eval-colour/ (PNG pairs).
set -euo pipefail
build=${1:-build}
out=${2:-out/eval-colour}
real=${REALBRUSH_REAL_DATA:-../shared/data/real}
mkdir -p "$out"
paint() {  # script library stem
  for m in L full; do "$build/runtime/rb-paint" "$1" --library "$2" -o "$out/$3-$m.png" --colour-model "$m"; done
}
rm -rf "$out/samples" "$out/colour.rblib"*
"$build/samples/rb-samples" make --out "$out/samples" --quick --media glitter,twotone
"$build/samples/rb-samples" load --samples "$out/samples" --library "$out/colour.rblib"
"$build/annotate/rb-annotate" extract "$out/colour.rblib"
cat > "$out/colour.json" <<'JSON'
{"version":1,"canvas":{"width":900,"height":420,"background":"#ffffff"},
 "strokes":[
  {"medium":"glitter","color":"#2060c0","seed":1,"width":40,"points":[[60,80],[300,60],[560,90],[840,70]]},
  {"medium":"glitter","color":"#208040","seed":2,"width":40,"svg":"M 60 180 C 300 120 560 240 840 170"},
  {"medium":"twotone","color":"#303030","seed":3,"width":40,"points":[[60,280],[300,260],[560,300],[840,270]]},
  {"medium":"twotone","color":"#d04080","seed":4,"width":40,"svg":"M 60 370 C 300 340 560 400 840 360"}]}
JSON
paint "$out/colour.json" "$out/colour.rblib" colour
photo="$real/textures/oil-ochre-on-white.png"
if [ ! -f "$photo" ]; then
  echo "[eval-colour] $photo not found: the real ochre stroke skipped"
  exit 0
fi
# The photo's stroke fills it edge to edge and no spine is suggested for so stubby a blob: a
# person would crop it with a margin and mark a spine along it. As a sample manifest
# (rb-samples load takes region and rough spine from it): 40% size, 40 px white border, JPEG.
mkdir -p "$out/ochre/ochre-oil"
convert "$photo" -resize 40% -bordercolor white -border 40 -quality 95 "$out/ochre/ochre-oil/ochre.jpg"
spine=$(for i in $(seq 0 15); do printf '[%d,240]' $((60 + i * 40)); done | sed 's/\]\[/],[/g')
cat > "$out/ochre/manifest.json" <<JSON
{"format_version":1,"media":["ochre-oil"],"seed":0,
 "photos":[{"file":"ochre-oil/ochre.jpg","width":720,"height":480,"kind":"shapes","medium":"ochre-oil"}],
 "exemplars":[{"name":"ochre-oil-01","medium":"ochre-oil","role":"shape","photo":"ochre-oil/ochre.jpg",
   "region":[8,8,704,464],"rough_spine":[$spine],"rough_background_spine":[],"before_photo":"","before_shift":[0,0],
   "crossing_angle_deg":0,"smear_operator":"","smudge_operator":"",
   "foreground":{"mask":"","spine":[],"width":[]},"background":{"mask":"","spine":[],"width":[]}}]}
JSON
rm -f "$out/ochre.rblib"*
"$build/samples/rb-samples" load --samples "$out/ochre" --library "$out/ochre.rblib"
"$build/annotate/rb-annotate" extract "$out/ochre.rblib"
cat > "$out/ochre.json" <<'JSON'
{"version":1,"canvas":{"width":760,"height":560,"background":"#ffffff"},
 "strokes":[
  {"medium":"ochre-oil","color":"#c89000","seed":1,"width":200,"points":[[80,140],[380,130],[680,150]]},
  {"medium":"ochre-oil","color":"#2050b0","seed":1,"width":200,"points":[[80,410],[380,400],[680,420]]}]}
JSON
paint "$out/ochre.json" "$out/ochre.rblib" ochre
echo "[eval-colour] wrote $out/{colour,ochre}-{L,full}.png"
