#!/usr/bin/env bash
# A fuzzer (tests/fuzz/fuzz_HARNESS.cpp: scene, the scene's text; dem, a DEM file; hydrograph,
# a source's hydrograph CSV; raster, a roughness raster or an image laid on a DEM; layer, a GIS layer of
# points as --sources or --gauges) with libFuzzer, AddressSanitizer and UndefinedBehaviorSanitizer:
# builds it with clang into build-fuzz/, then searches from its corpus (tests/fuzz/HARNESS_corpus, read only; what it finds
# new goes to build-fuzz/HARNESS_corpus) for SECONDS (default 300) on JOBS processes (default 1).
# A finding is written to build-fuzz/findings/ and ends the run with a failure: add the input to
# tests/fuzz/HARNESS_corpus with the fix, so that the replay (CTest fuzz.HARNESS_corpus) keeps it
# fixed.
# Usage: scripts/fuzz.sh [scene|dem|hydrograph|raster|layer] [SECONDS] [JOBS]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
HARNESS="${1:-scene}"
SECONDS_TO_RUN="${2:-300}"
JOBS="${3:-1}"
case "$HARNESS" in
  scene|dem|hydrograph|raster|layer) ;;
  *) echo "scripts/fuzz.sh: unknown harness '$HARNESS' (scene, dem, hydrograph, raster or layer)" >&2; exit 2 ;;
esac
bash "$ROOT/scripts/deps.sh"
command -v clang++ >/dev/null || sudo apt-get install -y clang
BUILD="$ROOT/build-fuzz"
FLAGS="-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGISFLUID_NATIVE=OFF -DGISFLUID_FUZZ=ON \
      -DGISFLUID_BUILD_TESTS=OFF -DGISFLUID_BUILD_BENCH=OFF -DGISFLUID_BUILD_VALIDATION=OFF \
      -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$FLAGS" -DCMAKE_C_FLAGS_RELWITHDEBINFO="$FLAGS" \
      -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >"$ROOT/build-fuzz.log" 2>&1 \
    || { cat "$ROOT/build-fuzz.log"; exit 1; }
cmake --build "$BUILD" -j"$(nproc)" --target "fuzz_$HARNESS" >>"$ROOT/build-fuzz.log" 2>&1 \
    || { tail -n 60 "$ROOT/build-fuzz.log"; exit 1; }
mkdir -p "$BUILD/${HARNESS}_corpus" "$BUILD/findings"
# the harnesses' input files (a worker killed at a timeout leaves its own behind)
trap 'rm -f /dev/shm/gisfluid-fuzz-* /tmp/gisfluid-fuzz-*' EXIT
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
# leaks inside the Debian libraries (GDAL's drivers), not gisfluid's: scripts/lsan.supp says which
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/scripts/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# one OpenMP thread: the search is over inputs, and each input's run stays deterministic
export OMP_NUM_THREADS=1
# 10 s an input (each runs in well under a second here, sanitizers and all: longer is a hang),
# 2 GiB of memory (the app's own bounds on what a scene or a DEM may allocate are far under it),
# inputs up to 32 KiB (a scene is a few, the DEM seeds up to 24)
cd "$BUILD"
./bin/"fuzz_$HARNESS" "$BUILD/${HARNESS}_corpus" "$ROOT/tests/fuzz/${HARNESS}_corpus" -max_total_time="$SECONDS_TO_RUN" \
    -jobs="$JOBS" -workers="$JOBS" -timeout=10 -rss_limit_mb=2048 -max_len=32768 -artifact_prefix="$BUILD/findings/" \
    -dict="$ROOT/tests/fuzz/$HARNESS.dict" -print_final_stats=1
