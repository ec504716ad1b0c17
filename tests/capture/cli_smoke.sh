#!/usr/bin/env bash
# rb-capture end to end: sheet, fake-camera series, import with duplicates and a bad file,
# calibration from a photographed sheet, grid and component splits, live view, errors.
set -euo pipefail
RB="$1"
HERE="$(cd "$(dirname "$0")" && pwd)"
# Only matters in the sanitizer build: libgphoto2's drivers leak on load (lsan.supp).
export LSAN_OPTIONS="suppressions=$HERE/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export ASAN_OPTIONS="fast_unwind_on_malloc=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
W="$(mktemp -d)"
trap 'rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL: $*" >&2; exit 1; }

"$RB" markers -o sheet.png >/dev/null
"$RB" markers -o sheet.pdf >/dev/null
[ "$(head -c 8 sheet.pdf)" = "%PDF-1.4" ] || fail "sheet.pdf is not a PDF"

# A photographed sheet with strokes in cells 1, 5 and 9, at an angle, unevenly lit, on a table.
convert sheet.png -resize 1240x1754 -fill none -stroke '#28233a' -strokewidth 34 \
  -draw "line 150,330 350,380" -draw "line 550,700 720,650" -draw "line 930,1050 1120,1100" drawn.png
photo() {
  convert "$1" -background '#303030' -virtual-pixel background -define distort:viewport=1500x1900+0+0 \
    -distort Perspective '0,0 140,90  1240,0 1320,60  1240,1754 1380,1800  0,1754 80,1760' +repage \
    \( -size 1900x1500 gradient:'#909090-#ffffff' -rotate 90 \) -compose multiply -composite \
    \( -size 1500x1900 xc:'#fff0d0' \) -compose multiply -composite "$2"
}
photo drawn.png strokes.jpg
convert sheet.png -resize 1240x1754 blank-src.png
photo blank-src.png blank.jpg

# Tethered series through the fake camera.
mkdir card
cp strokes.jpg card/IMG_0001.jpg
convert -size 300x200 xc:white -fill black -draw "circle 150,100 150,140" card/IMG_0002.png
out=$("$RB" capture --camera fake:card --library lib.rblib --medium ink --role smear --count 2 --interval 0)
grep -q "\[2/2\] IMG_0002.png: imported as capture 2" <<<"$out" || fail "capture: $out"

# Import: the same bytes again are skipped; a bad file is named and makes the exit status 1.
printf 'not a photo' > broken.jpg
set +e
out=$("$RB" import -q strokes.jpg broken.jpg --library lib.rblib --medium ink 2>&1)
rc=$?
set -e
[ $rc -eq 1 ] || fail "import exit status $rc"
grep -q "strokes.jpg: already in the library as capture 1" <<<"$out" || fail "duplicate: $out"
grep -q "broken.jpg: not a photo" <<<"$out" || fail "bad file: $out"
grep -q "0 imported, 1 duplicates skipped, 1 failed" <<<"$out" || fail "summary: $out"

# Calibration from the blank sheet (flat field, white, markers), referenced by capture 1.
out=$("$RB" calibrate --library lib.rblib --name day1 --flat blank.jpg --markers blank.jpg --apply-to 1 --px-per-mm 5)
grep -q "calibration 1 'day1'.*flat field, sheet rectified" <<<"$out" || fail "calibrate: $out"
"$RB" calibrated --library lib.rblib --capture 1 -o calibrated.png
[ "$(identify -format %wx%h calibrated.png)" = "1050x1485" ] || fail "rectified size $(identify -format %wx%h calibrated.png)"

out=$("$RB" split --library lib.rblib --capture 1 --mode grid --role shape)
grep -q "^3 exemplars from capture 1" <<<"$out" || fail "grid split: $out"
out=$("$RB" split --library lib.rblib --capture 1 --prefix comp)
grep -q "^3 exemplars from capture 1" <<<"$out" || fail "component split: $out"

# Live view: the fake gives a frame; the virtual gphoto2 camera says it cannot.
"$RB" liveview --camera fake:card -o frame.png
[ -s frame.png ] || fail "no live-view frame"
set +e
out=$("$RB" liveview --camera "Directory Browse@disk:$W/card" -o none.png 2>&1)
rc=$?
set -e
[ $rc -eq 3 ] || fail "liveview on Directory Browse exit status $rc"
grep -q "this camera does not support live view" <<<"$out" || fail "liveview message: $out"
[ ! -e none.png ] || fail "an output file was left after a failure"
"$RB" detect >/dev/null 2>&1 || fail "detect"
echo "cli smoke OK"
