#!/usr/bin/env bash
# Issue 18 through the tools: cli_hardening.sh CASE RB_CAPTURE RB_ANNOTATE RB_MEDIA RB_PAINT
set -euo pipefail
CASE="$1" CAP="$2" ANN="$3" MEDIA="$4" PAINT="$5"
W="$(mktemp -d)"
trap 'chmod -R u+w "$W" 2>/dev/null; rm -rf "$W"' EXIT
cd "$W"
fail() { echo "FAIL: $*" >&2; exit 1; }

# A dark stroke on paper, a few seeds of it (ImageMagick, as tests/capture does).
stroke() {  # stroke OUT.png SEED
  convert -size 360x200 xc:'#f2eee4' -fill '#2a2530' -stroke '#2a2530' -strokewidth 18 \
    -draw "path 'M 40,$((100 + $2)) C 120,40 220,160 320,$((90 + $2))'" -blur 0x1.2 "$1"
}
extracted_library() {  # LIB: one medium "ink" with two extracted shape exemplars
  mkdir -p photos
  stroke photos/a.png 0
  stroke photos/b.png 12
  "$CAP" import photos --library "$1" --medium ink --role shape -q >/dev/null
  "$ANN" extract "$1" >/dev/null 2>&1 || true
  local n
  n=$(sqlite3 "$1" "SELECT count(*) FROM exemplars WHERE state = 'extracted'")
  [ "$n" -ge 1 ] || fail "no exemplar extracted from the synthetic strokes"
}

case "$CASE" in
traversal)
  # Stored names that are paths must not make show --all write outside its folder.
  extracted_library lib.rblib
  sqlite3 lib.rblib "UPDATE media SET name = '../escaped'; UPDATE exemplars SET name = '../../evil' WHERE id = (SELECT min(id) FROM exemplars WHERE state = 'extracted')"
  mkdir -p out/folder
  echo keep > out/evil.png
  "$ANN" show lib.rblib --all -o out/folder >/dev/null 2>&1 || true
  [ ! -e out/escaped ] || fail "show --all created a folder beside FOLDER"
  [ "$(cat out/evil.png)" = keep ] || fail "show --all overwrote a file beside FOLDER"
  outside=$(find "$W" -name '*.png' -newer lib.rblib -not -path "$W/out/folder/*" -not -path "$W/photos/*" -not -path "$W/out/evil.png" | wc -l)
  [ "$outside" -eq 0 ] || fail "PNGs written outside FOLDER: $(find "$W" -name '*.png' -not -path "$W/out/folder/*")"
  [ -f "out/folder/..%2Fescaped/..%2F..%2Fevil.png" ] || fail "escaped overlay missing: $(find out/folder)"
  # check names them.
  set +e; "$MEDIA" check lib.rblib > check.txt 2>&1; rc=$?; set -e
  [ "$rc" -eq 1 ] || fail "check passed a library with path names"
  grep -q "medium 1 '../escaped': name contains '/'" check.txt || fail "check does not name the medium: $(cat check.txt)"
  # A full disk (file size limit) leaves no .tmp behind.
  sqlite3 lib.rblib "UPDATE media SET name = 'ink'"
  mkdir -p full
  set +e; (trap '' XFSZ; ulimit -f 1; "$ANN" show lib.rblib --all -o full >/dev/null 2>&1); rc=$?; set -e
  [ "$rc" -ne 0 ] || fail "show --all succeeded with a 1 KiB file size limit"
  [ -z "$(find full -name '*.tmp')" ] || fail "show --all left .tmp files: $(find full -name '*.tmp')"
  set +e; (trap '' XFSZ; ulimit -f 1; "$CAP" markers -o full/sheet.png >/dev/null 2>&1); rc=$?; set -e
  [ "$rc" -ne 0 ] || fail "markers succeeded with a 1 KiB file size limit"
  [ -z "$(find full -name '*.tmp*')" ] || fail "markers left .tmp files: $(find full -name '*.tmp*')"
  ;;
outputs)
  # A run that cannot write its trace leaves the old PNG (and writes no new one).
  extracted_library lib.rblib
  cat > s.json <<'JSON'
{"canvas": {"width": 240, "height": 160}, "strokes": [{"medium": "ink", "points": [[30, 80], [210, 70]]}]}
JSON
  "$PAINT" s.json -l lib.rblib -o out.png >/dev/null 2>&1 || fail "rb-paint failed on a valid script"
  cp out.png old.png
  set +e; "$PAINT" s.json -l lib.rblib -o out.png --trace no-such-folder/trace.json > run.txt 2>&1; rc=$?; set -e
  [ "$rc" -eq 1 ] || fail "rb-paint exit $rc with an unwritable trace: $(cat run.txt)"
  cmp -s out.png old.png || fail "a failed run replaced the old output PNG"
  [ -z "$(ls -a | grep '\.tmp')" ] || fail "temporary files left: $(ls -a)"
  # A tiny script asking for huge work is refused at once, naming the limit.
  echo '{"canvas":{"width":200,"height":200},"strokes":[{"medium":"ink","svg":"M 10 10 Q 1e9 1e9 20 20"}]}' > bomb.json
  start=$(date +%s)
  set +e; "$PAINT" bomb.json -l lib.rblib -o bomb.png > bomb.txt 2>&1; rc=$?; set -e
  [ "$rc" -eq 1 ] || fail "svg bomb: exit $rc"
  grep -q "lies outside the canvas and a margin" bomb.txt || fail "svg bomb message: $(cat bomb.txt)"
  [ $(( $(date +%s) - start )) -le 5 ] || fail "svg bomb took over 5 s"
  ;;
role_exemplar)
  # A capture left without the exemplar --role asked for (a kill between the two, before they
  # shared a transaction) is found by check and repaired by rerunning the import.
  mkdir -p photos
  stroke photos/a.png 0
  stroke photos/b.png 12
  "$CAP" import photos --library lib.rblib --medium ink --role shape -q > first.txt
  [ "$(sqlite3 lib.rblib 'SELECT count(*) FROM exemplars')" -eq 2 ] || fail "import --role did not add 2 exemplars"
  sqlite3 lib.rblib "PRAGMA foreign_keys = ON; DELETE FROM exemplars WHERE id = (SELECT max(id) FROM exemplars)"
  set +e; "$MEDIA" check lib.rblib > check.txt 2>&1; rc=$?; set -e
  [ "$rc" -eq 1 ] || fail "check passed a capture without its exemplar: $(cat check.txt)"
  grep -q "imported with --role shape but has no exemplar" check.txt || fail "check message: $(cat check.txt)"
  "$CAP" import photos --library lib.rblib --medium ink --role shape -q > rerun.txt
  grep -q "added its missing shape exemplar" rerun.txt || fail "rerun did not add the exemplar: $(cat rerun.txt)"
  grep -q "1 missing exemplars added" rerun.txt || fail "rerun summary: $(cat rerun.txt)"
  [ "$(sqlite3 lib.rblib 'SELECT count(*) FROM exemplars')" -eq 2 ] || fail "rerun: exemplar count"
  "$MEDIA" check lib.rblib >/dev/null 2>&1 || fail "check fails after the rerun"
  ;;
concurrent)
  # Two imports of one folder into one new library at once: both succeed, each photo once,
  # a photo the other stored first is a duplicate.
  mkdir -p photos
  for i in 0 1 2 3 4 5; do stroke photos/p$i.png $((i * 5)); done
  for t in 1 2 3 4 5 6; do
    rm -f c.rblib c.rblib-wal c.rblib-shm
    "$CAP" import photos --library c.rblib --medium ink --role shape -q > a.txt 2> a.err & pa=$!
    "$CAP" import photos --library c.rblib --medium ink --role shape -q > b.txt 2> b.err & pb=$!
    set +e; wait $pa; ra=$?; wait $pb; rb=$?; set -e
    [ "$ra" -eq 0 ] && [ "$rb" -eq 0 ] || fail "trial $t: exit $ra/$rb: $(cat a.err b.err)"
    [ "$(sqlite3 c.rblib 'SELECT count(*) FROM captures')" -eq 6 ] || fail "trial $t: captures"
    [ "$(sqlite3 c.rblib 'SELECT count(*) FROM exemplars')" -eq 6 ] || fail "trial $t: exemplars"
    [ "$(sqlite3 c.rblib 'SELECT count(*) FROM media')" -eq 1 ] || fail "trial $t: media"
  done
  ;;
escapes)
  # Names with terminal escapes are printed escaped.
  mkdir -p photos
  stroke photos/a.png 0
  "$CAP" import photos --library lib.rblib --medium ink -q >/dev/null
  sqlite3 lib.rblib "UPDATE media SET name = 'ink' || char(27) || '[2J' || char(10) || 'fake  9  9'"
  "$MEDIA" list lib.rblib > list.txt 2>&1 || true
  "$MEDIA" info lib.rblib >> list.txt 2>&1 || true
  if grep -q $'\x1b' list.txt; then fail "raw ESC printed"; fi
  grep -q 'ink\\x1b\[2J\\x0afake' list.txt || fail "escaped name not shown: $(cat -v list.txt)"
  if grep -q '^fake' list.txt; then fail "a faked row was printed"; fi
  ;;
*) fail "unknown case $CASE" ;;
esac
echo "ok: $CASE"
