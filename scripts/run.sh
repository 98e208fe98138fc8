#!/usr/bin/env bash
# The main job on the bundled data: builds gisfluid, then water from a source on the slopes of
# the Jacksboro fault DEM (UTM, 90 m), 300 frames headless, with a summary and out/stats.json.
# Extra arguments go to gisfluid (e.g. --frames 100, --set fluid.method=paper).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/build.sh"
mkdir -p "$ROOT/out"
cd "$ROOT"
exec "$ROOT/build/bin/gisfluid" data/scenes/jacksboro_utm.json --headless --stats out/stats.json "$@"
