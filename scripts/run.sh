#!/usr/bin/env bash
# The main job on the bundled data: builds gisfluid, then water from a source in a valley of the
# Jacksboro fault DEM (UTM, 90 m; data/scenes/jacksboro_utm.json).
#   with a display ($DISPLAY set and reachable): opens the viewer window (click to add sources,
#     h for help, Esc to quit); the run summary goes to out/stats.json;
#   without one: 300 frames headless, the last frame in out/demo.png, the summary in
#     out/stats.json.
# Extra arguments go to gisfluid (e.g. --frames 100, --set fluid.method=paper, --headless).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/build.sh"
mkdir -p "$ROOT/out"
cd "$ROOT"
SCENE=data/scenes/jacksboro_utm.json
headless=0
for a in "$@"; do [ "$a" = "--headless" ] && headless=1; done
if [ "$headless" -eq 0 ] && [ -n "${DISPLAY:-}" ] && xdotool getdisplaygeometry >/dev/null 2>&1; then
  echo "gisfluid: opening the viewer on $SCENE (display $DISPLAY; h: help, Esc: quit)"
  exec "$ROOT/build/bin/gisfluid" "$SCENE" --stats out/stats.json "$@"
fi
echo "gisfluid: no display: running headless on $SCENE, writing out/demo.png and out/stats.json"
extra=(--headless)
[ "$headless" -eq 1 ] && extra=()
"$ROOT/build/bin/gisfluid" "$SCENE" "${extra[@]}" --screenshot out/demo.png --stats out/stats.json "$@"
echo "gisfluid: image: $ROOT/out/demo.png"
echo "gisfluid: stats: $ROOT/out/stats.json"
