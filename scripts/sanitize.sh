#!/usr/bin/env bash
# The sanitizer run: builds gisfluid and its unit tests with AddressSanitizer and
# UndefinedBehaviorSanitizer into build-asan/ (portable flags: no -march=native, so valgrind and
# older CPUs run it too), then runs the unit tests and the command-line cases that feed the
# program bad and hostile input (labels "unit" and "safety", and the bad-input cases). Any finding
# (a memory error, a leak, undefined behaviour) ends the test that hit it with a failure.
# Usage: scripts/sanitize.sh [extra ctest arguments]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/deps.sh"
JOBS="${GISFLUID_JOBS:-$(nproc)}"
BUILD="$ROOT/build-asan"
FLAGS="-O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGISFLUID_NATIVE=OFF \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$FLAGS" -DCMAKE_C_FLAGS_RELWITHDEBINFO="$FLAGS" \
      -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >"$ROOT/build-asan.log" 2>&1 \
    || { cat "$ROOT/build-asan.log"; exit 1; }
# only what the run needs: the program, the unit tests, the shader-source tool that the unit
# label's shader check runs and the fuzzers' corpus replays (no benchmarks, no validation tools)
targets=(gisfluid gisfluid-shader-source fuzz_scene_replay fuzz_dem_replay fuzz_hydrograph_replay fuzz_raster_replay fuzz_layer_replay)
for t in "$ROOT"/tests/unit/*.cpp; do targets+=("$(basename "$t" .cpp)"); done
cmake --build "$BUILD" -j"$JOBS" --target "${targets[@]}" >>"$ROOT/build-asan.log" 2>&1 \
    || { tail -n 60 "$ROOT/build-asan.log"; exit 1; }
echo "gisfluid: sanitizer build in $BUILD (log: build-asan.log)"
cd "$BUILD"
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1:halt_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/scripts/lsan.supp:print_suppressions=0}"
# Left to the main suite (scripts/test.sh): the DEM reader's peak-memory bound, which measures
# RSS that the sanitizer's shadow memory and quarantine inflate, and a block started at 8x its
# rest density, whose tiny steps take minutes at the sanitizer's speed.
EXCLUDE='OpensAHugeSparseGeoTiffDownsampledWithinTheCellBudget|ABlockAtHalfTheRestSpacingStartsCompressed'
OMP_WAIT_POLICY=passive OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" \
    ctest --output-on-failure -j"${GISFLUID_TEST_JOBS:-2}" -L "unit|safety" -E "$EXCLUDE" "$@"
OMP_WAIT_POLICY=passive OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" \
    ctest --output-on-failure -j"${GISFLUID_TEST_JOBS:-2}" -R "^cli\.bad_input\." "$@"
