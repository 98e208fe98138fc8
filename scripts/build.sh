#!/usr/bin/env bash
# Installs what is missing, configures and builds gisfluid into build/ (Release).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/deps.sh"
JOBS="${GISFLUID_JOBS:-$(nproc)}"
cmake -S "$ROOT" -B "$ROOT/build" -DCMAKE_BUILD_TYPE=Release >"$ROOT/build.log" 2>&1 || { cat "$ROOT/build.log"; exit 1; }
cmake --build "$ROOT/build" -j"$JOBS" >>"$ROOT/build.log" 2>&1 || { tail -n 60 "$ROOT/build.log"; exit 1; }
echo "gisfluid: built into $ROOT/build/bin (log: build.log)"
