#!/usr/bin/env bash
# bench.flood_terrain: gisfluid-bench --write-flood-terrain / --check-flood-terrain / --flood-terrain.
set -uo pipefail
BENCH="$1"; DIR="$2"
rm -rf "$DIR" && mkdir -p "$DIR"
fail() { echo "FAIL: $*"; exit 1; }
"$BENCH" --write-flood-terrain "$DIR/t.cbor" || fail "write"
[ -f "$DIR/t.cbor" ] && [ ! -e "$DIR/t.cbor.partial" ] || fail "no whole file written"
"$BENCH" --check-flood-terrain "$DIR/t.cbor" 2>"$DIR/check.txt" || fail "the file does not hold the DEM: $(cat "$DIR/check.txt")"
grep -q "344 x 363 nodes" "$DIR/check.txt" || fail "unexpected grid: $(cat "$DIR/check.txt")"
head -c 4000 "$DIR/t.cbor" >"$DIR/cut.cbor"
"$BENCH" --check-flood-terrain "$DIR/cut.cbor" 2>"$DIR/cut.txt"; rc=$?
[ "$rc" -eq 2 ] || fail "a cut file gave exit $rc, not 2"
grep -q "cut.cbor" "$DIR/cut.txt" || fail "the message does not name the file: $(cat "$DIR/cut.txt")"
"$BENCH" --flood-terrain "$DIR/cut.cbor" --gpu-summary "$DIR/s.json" --gpu-sizes 1000 2>"$DIR/sum.txt"; rc=$?
[ "$rc" -ne 0 ] || fail "the summary ran on a cut terrain file"
grep -q "cut.cbor" "$DIR/sum.txt" || fail "the summary's message does not name the file: $(tail -3 "$DIR/sum.txt")"
"$BENCH" --flood-terrain 2>/dev/null; [ $? -eq 2 ] || fail "--flood-terrain without a file was not refused"
echo "bench.flood_terrain: ok ($(stat -c %s "$DIR/t.cbor") bytes)"
