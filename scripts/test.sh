#!/usr/bin/env bash
# The test command: installs what is missing, builds, runs every test with CTest.
# Exits non-zero when any test fails.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/build.sh"
cd "$ROOT/build"
# Two test processes at once on two cores: each keeps to one OpenMP thread, so they do not
# fight over the cores (the tests check results, never speed).
# Passive waiting: a spinning OpenMP thread would burn the slice the other test needs.
OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}" ctest --output-on-failure -j"${GISFLUID_TEST_JOBS:-2}" "$@"
