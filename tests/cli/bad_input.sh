#!/usr/bin/env bash
# One bad-input case: gisfluid must exit with code 2 and one message on stderr that names the
# file, key or value; never a crash, a signal or a hang; never a half-written output file.
# usage: bad_input.sh CASE GISFLUID SOURCE_DIR BINARY_DIR
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"; BIN="$4"
FIX="$SRC/tests/fixtures"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
UTM="$SRC/data/jacksboro_utm16n_90m.tif"
ascii_grid() {  # ascii_grid FILE NCOLS NROWS VALUE
    { echo "ncols $2"; echo "nrows $3"; echo "xllcorner 0"; echo "yllcorner 0"; echo "cellsize 10";
      echo "NODATA_value -9999";
      for ((r = 0; r < $3; r++)); do line=""; for ((c = 0; c < $2; c++)); do line+="$4 "; done; echo "$line"; done; } > "$1"
}
expect=""      # text the message must contain
args=()
case "$CASE" in
  missing_file)     args=("$TMP/no_such_dem.tif"); expect="no_such_dem.tif" ;;
  empty_file)       args=("$FIX/empty.tif"); expect="empty.tif" ;;
  truncated)        args=("$FIX/truncated.tif"); expect="truncated.tif" ;;
  not_a_raster)     args=("$FIX/not_a_raster.txt"); expect="not_a_raster.txt" ;;
  all_nodata)       args=("$FIX/all_nodata.tif"); expect="nodata" ;;
  multi_band)       args=("$FIX/three_band.tif"); expect="band" ;;
  no_georeference)  args=("$FIX/no_georef.tif"); expect="georef" ;;
  two_by_two)       ascii_grid "$TMP/tiny.asc" 2 2 100; args=("$TMP/tiny.asc"); expect="tiny.asc" ;;
  one_by_five)      args=("$FIX/one_by_five.tif"); expect="one_by_five.tif" ;;
  malformed_scene)  printf '{ "terrain": { "dem": "x.tif" ,\n' > "$TMP/broken.json"; args=("$TMP/broken.json"); expect="broken.json" ;;
  empty_scene)      : > "$TMP/empty.json"; args=("$TMP/empty.json"); expect="empty.json" ;;
  unknown_key)      printf '{"terrain":{"dem":"%s"},"fluid":{"stifness":1e6}}' "$UTM" > "$TMP/typo.json"; args=("$TMP/typo.json"); expect="fluid.stifness" ;;
  wrong_type)       printf '{"terrain":{"dem":"%s"},"time":{"frames":"many"}}' "$UTM" > "$TMP/type.json"; args=("$TMP/type.json"); expect="time.frames" ;;
  out_of_range)     args=("$UTM" --set fluid.particle_radius=-1); expect="fluid.particle_radius" ;;
  nan_value)        args=("$UTM" --set fluid.viscosity=nan); expect="fluid.viscosity" ;;
  unknown_method)   args=("$UTM" --set fluid.method=magic); expect="fluid.method" ;;
  dfsph_paper_lists) args=("$UTM" --set fluid.method=dfsph --set neighbors.method=paper); expect="neighbors.method" ;;
  scene_dem_missing) printf '{"terrain":{"dem":"nowhere/gone.tif"}}' > "$TMP/s.json"; args=("$TMP/s.json"); expect="gone.tif" ;;
  source_outside)   args=("$UTM" --source 10,20); expect="outside" ;;
  source_in_terrain) printf '{"terrain":{"dem":"%s"},"sources":[{"x":745834,"y":4051181,"elevation":10}]}' "$UTM" > "$TMP/s.json"; args=("$TMP/s.json"); expect="inside the terrain" ;;
  source_syntax)    args=("$UTM" --source 745834,abc); expect="abc" ;;
  source_negative_q) args=("$UTM" --source 745834,4051181,-5); expect="--source" ;;
  bad_frames)       args=("$UTM" --frames -3); expect="frames" ;;
  unknown_option)   args=("$UTM" --bogus); expect="bogus" ;;
  no_input)         args=(); expect="input" ;;
  stats_unwritable) args=("$UTM" --frames 1 --source 745834,4051181 --stats "$TMP/no/such/dir/stats.json"); expect="stats.json" ;;
  manning_missing)  args=("$UTM" --set "terrain.manning_raster=$TMP/no_such_n.tif"); expect="no_such_n.tif" ;;
  manning_out_of_range)  # n = 0.3 is no bed (Strickler's k_s would be 5 km)
    { echo "ncols 4"; echo "nrows 4"; echo "xllcorner 730939"; echo "yllcorner 4036556"; echo "cellsize 9000";
      for r in 1 2 3 4; do echo "0.03 0.3 0.03 0.03"; done; } > "$TMP/n.asc"
    args=("$UTM" --set "terrain.manning_raster=$TMP/n.asc"); expect="Manning's n 0.3" ;;
  manning_class_codes)  # a land-cover map (class codes) given where n is wanted
    { echo "ncols 4"; echo "nrows 4"; echo "xllcorner 730939"; echo "yllcorner 4036556"; echo "cellsize 9000";
      for r in 1 2 3 4; do echo "41 42 21 90"; done; } > "$TMP/lc.asc"
    args=("$UTM" --set "terrain.manning_raster=$TMP/lc.asc"); expect="land-cover class" ;;
  manning_on_synthetic) printf '{"terrain":{"synthetic":{"type":"flat"},"manning_raster":"n.tif"}}' > "$TMP/s.json"; args=("$TMP/s.json"); expect="terrain.manning_raster" ;;
  imagery_missing)  args=("$UTM" --imagery "$TMP/no_such_image.tif"); expect="no_such_image.tif" ;;
  imagery_not_a_raster) args=("$UTM" --imagery "$FIX/not_a_raster.txt"); expect="not_a_raster.txt" ;;
  imagery_no_georef) args=("$UTM" --imagery "$FIX/no_georef.tif"); expect="no_georef.tif" ;;
  imagery_fifo)     mkfifo "$TMP/image.fifo"; args=("$UTM" --set "terrain.imagery=$TMP/image.fifo"); expect="image.fifo" ;;
  imagery_no_overlap)  # the crater's local metres are nowhere near the UTM DEM
    gdal_translate -q -of GTiff -a_srs EPSG:32616 -a_ullr 0 610 870 0 "$SRC/data/volcano_maungawhau_10m.asc" "$TMP/far.tif"
    args=("$UTM" --imagery "$TMP/far.tif"); expect="does not overlap" ;;
  imagery_is_an_output) args=("$UTM" --imagery "$TMP/out.tif" --max-depth "$TMP/out.tif"); expect="out.tif" ;;
  imagery_on_synthetic) printf '{"terrain":{"synthetic":{"type":"flat"},"imagery":"i.tif"}}' > "$TMP/s.json"; args=("$TMP/s.json"); expect="terrain.imagery" ;;
  unknown_device)   args=("$UTM" --set fluid.device=tpu); expect="fluid.device" ;;
  gpu_paper)        args=("$SRC/data/scenes/dam_break_box.json" --gpu --set fluid.method=paper); expect="wcsph and dfsph only, not 'paper'" ;;
  gpu_click_headless) args=("$SRC/data/scenes/dam_break_box.json" --gpu --set fluid.method=wcsph --set terrain.bed_friction=none --click 10,10); expect="--click" ;;
  *) echo "unknown case $CASE"; exit 1 ;;
esac
timeout 120 "$EXE" "${args[@]}" --headless >"$TMP/out" 2>"$TMP/err" </dev/null
rc=$?
echo "gisfluid ${args[*]} -> exit $rc"; echo "stderr:"; cat "$TMP/err"
if [ "$rc" -ne 2 ]; then echo "FAIL: expected exit 2, got $rc"; exit 1; fi
if ! grep -qiF -- "$expect" "$TMP/err"; then echo "FAIL: message does not name '$expect'"; exit 1; fi
lines=$(grep -c . "$TMP/err")
if [ "$lines" -gt 3 ]; then echo "FAIL: $lines lines on stderr, expected one clear message"; exit 1; fi
if ls "$TMP"/no 2>/dev/null | grep -q .; then echo "FAIL: an output file was left"; exit 1; fi
if grep -qiE "terminate|abort|core dumped|segmentation" "$TMP/err"; then echo "FAIL: crash text"; exit 1; fi
echo "ok"
