#!/bin/bash
# End to end through a real X server (run under xvfb-run): start rb-paint-app with a library,
# wait for it to load, drag a stroke with xdotool, save the session with Ctrl+S through the
# file dialog, and check rb-paint renders the saved script.
# Usage: e2e_xvfb.sh RB_PAINT_APP RB_PAINT LIBRARY WORKDIR
set -euo pipefail
app=$1 rbpaint=$2 library=$3 work=$4
export QT_QPA_PLATFORM=xcb  # a real X server, even when the caller set offscreen for the other tests
rm -rf "$work" && mkdir -p "$work" && cd "$work"
# Settings and autosaves here, not in the user's folders (and none from an earlier run).
export XDG_CONFIG_HOME="$work/config" XDG_DATA_HOME="$work/data"
"$app" "$library" --size 600x400 > app.log 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
wid=""
for _ in $(seq 1 120); do  # the title names the library once it has loaded
  wid=$(xdotool search --name "RealBrush - $(basename "$library")" 2>/dev/null | head -1 || true)
  [ -n "$wid" ] && break
  sleep 0.5
done
[ -n "$wid" ] || { echo "library never loaded"; cat app.log; exit 1; }
eval "$(xdotool getwindowgeometry --shell "$wid")"
cx=$((X + WIDTH / 2)); cy=$((Y + HEIGHT / 2))
xdotool mousemove $((cx - 200)) $((cy - 40)) mousedown 1
for i in $(seq 0 40); do xdotool mousemove $((cx - 200 + i * 10)) $((cy - 40 + i * 2)); sleep 0.01; done
xdotool mouseup 1
sleep 1
xdotool key ctrl+s  # no window manager: keys go to the window under the pointer
dialog=""
for _ in $(seq 1 40); do  # a loaded machine may take a while to open the file dialog
  dialog=$(xdotool search --name "Save session as rb-paint script" 2>/dev/null | head -1 || true)
  [ -n "$dialog" ] && break
  sleep 0.5
done
[ -n "$dialog" ] || { echo "the save dialog never opened"; cat app.log; exit 1; }
sleep 0.5  # let it take the keyboard
xdotool key Return  # the dialog proposes painting.json in the working folder
for _ in $(seq 1 20); do [ -s painting.json ] && break; sleep 0.5; done
import -window root screen.png || true
[ -s painting.json ] || { echo "no painting.json saved"; cat app.log; exit 1; }
strokes=$(python3 -c 'import json,sys; print(len(json.load(open("painting.json"))["strokes"]))')
[ "$strokes" = 1 ] || { echo "expected 1 stroke in painting.json, got $strokes"; exit 1; }
"$rbpaint" painting.json --library "$library" -o painting.png

# Unsaved work: Ctrl+Q asks; Escape (Cancel) keeps the app running.
xdotool mousemove $((cx - 150)) $((cy + 60)) mousedown 1
for i in $(seq 0 30); do xdotool mousemove $((cx - 150 + i * 10)) $((cy + 60 - i)); sleep 0.01; done
xdotool mouseup 1
sleep 1
xdotool key ctrl+q
asked=""
for _ in $(seq 1 20); do
  asked=$(xdotool search --name "Unsaved painting" 2>/dev/null | head -1 || true)
  [ -n "$asked" ] && break
  sleep 0.5
done
[ -n "$asked" ] || { echo "Ctrl+Q with an unsaved stroke did not ask"; cat app.log; exit 1; }
import -window root unsaved-prompt.png || true
xdotool key Escape
sleep 1
kill -0 $pid 2>/dev/null || { echo "Cancel quit anyway"; exit 1; }
kill $pid; wait $pid 2>/dev/null || true

# The documented `--session FILE` (a spelling Qt would take for itself) opens the session.
"$app" "$library" --session painting.json > app2.log 2>&1 &
pid=$!
opened=""
for _ in $(seq 1 120); do  # the title names the session once it is painted
  opened=$(xdotool search --name "painting.json" 2>/dev/null | head -1 || true)
  [ -n "$opened" ] && break
  sleep 0.5
done
[ -n "$opened" ] || { echo "--session painting.json was not opened"; cat app2.log; exit 1; }
echo "e2e: 1 stroke painted through X, saved, re-rendered by rb-paint; Ctrl+Q asked; --session FILE opened"
