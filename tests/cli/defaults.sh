#!/usr/bin/env bash
# Defaults that show the water (issue 19): a small source on a coarse DEM gets a radius that
# shows it in its first frame; --source entries compose with --set sources.N.*; a source under
# one particle a frame is noted with the radius that would show it.
# usage: defaults.sh CASE GISFLUID SOURCE_DIR
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
cd "$SRC"
fail() { echo "FAIL: $*"; exit 1; }
DEM=data/jacksboro_utm16n_90m.tif
stat() {  # stat FILE PYTHON-EXPRESSION-OF-s: prints it
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}
case "$CASE" in
  small_source_shows)
    # 5 m^3/s on 90 m cells: at cell/20 (4.5 m, 729 m^3 a particle) it emitted one particle every
    # 146 s, so 10 s showed nothing; the smallest source's rule gives r = 0.999 (5/240)^(1/3) =
    # 0.275 m, 30 particles a second: 50 m^3 in 10 s are 300 particles (less the last layer's rest).
    "$EXE" $DEM --source 745834,4051181,5 --seconds 10 --headless --stats "$TMP/s.json" 2>"$TMP/err" ||
      { cat "$TMP/err"; fail "exit $?"; }
    cat "$TMP/err"
    stat "$TMP/s.json" '(s["particles"], s["particle_radius_m"], s["particle_radius_rule"], s["notes"])'
    [ "$(stat "$TMP/s.json" 's["particle_radius_rule"]')" = "smallest source" ] || fail "rule"
    stat "$TMP/s.json" 'abs(s["particle_radius_m"] - 0.999 * (5/240)**(1/3)) < 1e-5' | grep -qx True || fail "radius"
    stat "$TMP/s.json" '280 <= s["particles"] <= 301' | grep -qx True || fail "particles not in [280, 301]"
    stat "$TMP/s.json" 's["below_terrain"] == 0 and s["nan_particles"] == 0' | grep -qx True || fail "below/nan"
    stat "$TMP/s.json" 'len(s["notes"]) == 0' | grep -qx True || fail "a note for a source the radius shows"
    # and from the first frame on
    "$EXE" $DEM --source 745834,4051181,5 --frames 1 --headless -q --stats "$TMP/f.json" || fail "1 frame"
    stat "$TMP/f.json" 's["particles"] >= 1' | grep -qx True || fail "no particle in the first frame"
    ;;
  source_composes_with_set)
    # --source is sources.0 of a bare DEM: --set sources.0.end reaches it (it used to fail with
    # "missing required key 'x'"); 5 m^3/s for 5 s are 25 m^3, emitted to half a particle
    "$EXE" $DEM --source 745834,4051181,5 --set sources.0.end=5 --seconds 10 --headless \
      --stats "$TMP/s.json" 2>"$TMP/err" || { cat "$TMP/err"; fail "exit $?"; }
    stat "$TMP/s.json" '(s["scheduled_volume_m3"], s["emitted_volume_m3"], s["sources"])'
    stat "$TMP/s.json" 'abs(s["scheduled_volume_m3"] - 25) < 1e-6' | grep -qx True || fail "scheduled != 25 m^3"
    stat "$TMP/s.json" 'abs(s["emitted_volume_m3"] - 25) <= 0.5 * (2*s["particle_radius_m"])**3' | grep -qx True ||
      fail "emitted != 25 m^3"
    # after a scene's own source: the scene's is sources.0, the --source sources.1 (r set: beside
    # 20000 m^3/s the small source's radius would hit the particle budget, 200k in 5 s)
    "$EXE" data/scenes/jacksboro_utm.json --source 745834,4051181,5 --set sources.1.start=2 --set fluid.particle_radius=4.5 \
      --set sources.1.end=4 --seconds 5 --headless -q --stats "$TMP/j.json" || fail "scene + --source"
    stat "$TMP/j.json" 'abs(s["scheduled_volume_m3"] - (20000*5 + 5*2)) < 1e-3' | grep -qx True ||
      fail "scene + --source: scheduled $(stat "$TMP/j.json" 's["scheduled_volume_m3"]')"
    # a bad --source is still named as typed
    "$EXE" $DEM --source 1,2,5 --set sources.0.end=5 --headless -q 2>"$TMP/err"; rc=$?
    cat "$TMP/err"
    [ "$rc" -eq 2 ] && grep -q "^gisfluid: --source 1,2,5: source (1, 2) lies outside the DEM" "$TMP/err" ||
      fail "outside: exit $rc"
    "$EXE" $DEM --source 1,abc --headless -q 2>"$TMP/err"; rc=$?
    cat "$TMP/err"
    [ "$rc" -eq 2 ] && grep -q "^gisfluid: --source 1,abc" "$TMP/err" || fail "malformed: exit $rc"
    ;;
  faint_source_note)
    # with r set to 4.5 m a 5 m^3/s source emits 0.000229 particles a frame (5 / 30 / 729):
    # noted in --stats and on stderr, with the radius that shows it
    "$EXE" $DEM --source 745834,4051181,5 --set fluid.particle_radius=4.5 --frames 3 --headless \
      --stats "$TMP/s.json" 2>"$TMP/err" || { cat "$TMP/err"; fail "exit $?"; }
    cat "$TMP/err"
    grep -q -- "note: --source 745834,4051181,5 at (74583[34].*, 405118[01].*): 5 m^3/s emits 0.000229 particles a frame" "$TMP/err" ||
      fail "no note on stderr"
    stat "$TMP/s.json" 'any("0.000229 particles a frame" in n and "fluid.particle_radius 0.275" in n for n in s["notes"])' |
      grep -qx True || fail "no note in --stats notes"
    ;;
  *) fail "unknown case $CASE" ;;
esac
echo "ok: $CASE"
