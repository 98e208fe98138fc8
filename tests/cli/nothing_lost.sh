#!/usr/bin/env bash
# Nothing lost (issue 18): an output never touches an input or another output, a special file is
# never replaced, an input that is not a file is refused without waiting, numbers that slip
# through CLI parsers are refused by name, and Ctrl-C / SIGTERM keep every result.
# Every case checks, besides its own assertions: the checksum of every input is unchanged, no
# ".partial" is left anywhere in the case's folder, and no crash text.
# usage: nothing_lost.sh CASE GISFLUID SOURCE_DIR BINARY_DIR
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"; BIN="$4"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cp "$SRC/data/jacksboro_utm16n_90m.tif" "$TMP/dem.tif"
DEM="$TMP/dem.tif"
SRCXY="745834,4051181"
# a small, fast scene on the copied DEM
cat > "$TMP/scene.json" <<EOF
{ "terrain": { "dem": "dem.tif", "nodata": 0 },
  "fluid": { "method": "wcsph", "particle_radius": 9 },
  "sources": [ { "x": 745834, "y": 4051181, "hydrograph": "q.csv" } ],
  "time": { "frame_dt": 0.25, "frames": 8 } }
EOF
printf 'time_s,discharge_m3s\n0,2000\n100,2000\n' > "$TMP/q.csv"
# a Manning's n raster over the DEM (4 x 4 cells of 9 km)
{ echo "ncols 4"; echo "nrows 4"; echo "xllcorner 730939"; echo "yllcorner 4036556"; echo "cellsize 9000";
  for r in 1 2 3 4; do echo "0.03 0.03 0.03 0.03"; done; } > "$TMP/n.asc"
gdal_translate -q -of GTiff -a_srs EPSG:32616 "$TMP/n.asc" "$TMP/n.tif" || fail "gdal_translate"
mkdir -p "$TMP/out" "$TMP/sub"
INPUTS=("$DEM" "$TMP/scene.json" "$TMP/q.csv" "$TMP/n.tif")
sums() { sha256sum "${INPUTS[@]}"; }
sums > "$TMP/sums.before"

expect_rc=2; expect=(); args=(); quick=1
case "$CASE" in
  # ---- an output on an input ----
  max_depth_is_dem)       args=("$DEM" --max-depth "$DEM"); expect=("--max-depth" "the input DEM") ;;
  max_depth_alias_dem)    args=("$TMP/scene.json" --max-depth "$TMP/sub/../dem.tif"); expect=("--max-depth" "terrain.dem") ;;
  max_depth_symlink_dem)  ln -s dem.tif "$TMP/link.tif"; INPUTS+=("$TMP/link.tif"); sums > "$TMP/sums.before"
                          args=("$TMP/scene.json" --max-depth "$TMP/link.tif"); expect=("link.tif" "terrain.dem") ;;
  max_depth_hardlink_dem) ln "$DEM" "$TMP/hard.tif"
                          args=("$TMP/scene.json" --max-depth "$TMP/hard.tif"); expect=("hard.tif" "terrain.dem") ;;
  stats_is_scene)         args=("$TMP/scene.json" --stats "$TMP/scene.json"); expect=("--stats" "the input scene") ;;
  stats_on_dem)           args=("$TMP/scene.json" --stats "$DEM"); expect=("--stats" ".json") ;;
  max_speed_is_manning)   args=("$TMP/scene.json" --set "terrain.manning_raster=n.tif" --max-speed "$TMP/n.tif")
                          expect=("--max-speed" "terrain.manning_raster") ;;
  screenshot_is_dem_png)  cp "$DEM" "$TMP/dem.png"; INPUTS+=("$TMP/dem.png"); sums > "$TMP/sums.before"
                          args=("$TMP/dem.png" --source "$SRCXY" --screenshot "$TMP/dem.png"); expect=("--screenshot" "the input DEM") ;;
  timeseries_is_hydrograph) args=("$TMP/scene.json" --timeseries "$TMP/q.csv"); expect=("--timeseries" "sources[0].hydrograph") ;;
  # ---- special files ----
  stats_device)           mknod "$TMP/full.json" c 1 7 || fail "mknod"
                          args=("$TMP/scene.json" --stats "$TMP/full.json"); expect=("full.json" "character device") ;;
  timeseries_fifo)        mkfifo "$TMP/out.csv"; args=("$TMP/scene.json" --timeseries "$TMP/out.csv"); expect=("out.csv" "FIFO") ;;
  raster_folder)          mkdir "$TMP/d.tif"; args=("$TMP/scene.json" --max-depth "$TMP/d.tif"); expect=("d.tif" "folder") ;;
  # ---- two outputs on one file ----
  two_rasters_alias)      args=("$TMP/scene.json" --max-depth "$TMP/out/a.tif" --arrival "$TMP/./out/a.tif")
                          expect=("--arrival" "--max-depth" "same file") ;;
  particles_mesh_same)    args=("$TMP/scene.json" --export-particles "$TMP/x.ply" --export-mesh "$TMP/sub/../x.ply")
                          expect=("--export-mesh" "--export-particles" "same file") ;;
  every_numbered_clash)   args=("$TMP/scene.json" --export-particles "$TMP/p.ply" --every 2 --export-mesh "$TMP/p_000004.ply")
                          expect=("--every 2" "--export-mesh") ;;
  # ---- extensions and empty paths ----
  stats_wrong_extension)  args=("$TMP/scene.json" --stats "$TMP/out/s.tif"); expect=("--stats" ".json") ;;
  screenshot_jpg)         args=("$TMP/scene.json" --screenshot "$TMP/out/s.jpg"); expect=("--screenshot" ".png") ;;
  stats_empty)            args=("$TMP/scene.json" --stats ""); expect=("--stats" "empty") ;;
  max_depth_empty)        args=("$TMP/scene.json" --max-depth ""); expect=("--max-depth" "empty") ;;
  screenshot_empty)       args=("$TMP/scene.json" --screenshot ""); expect=("--screenshot" "empty") ;;
  screenshot_proc)        args=("$TMP/scene.json" --frames 100000 --screenshot /proc/x.png); expect=("/proc/x.png") ;;
  # ---- inputs that are not files: refused at once ----
  dem_fifo)               mkfifo "$TMP/fifo.tif"; args=("$TMP/scene.json" --set terrain.dem=fifo.tif); expect=("fifo.tif" "FIFO") ;;
  bare_dem_fifo)          mkfifo "$TMP/fifo.tif"; args=("$TMP/fifo.tif"); expect=("fifo.tif" "FIFO") ;;
  scene_fifo)             mkfifo "$TMP/fifo.json"; args=("$TMP/fifo.json"); expect=("fifo.json" "FIFO") ;;
  hydrograph_zero_device) mknod "$TMP/zero.csv" c 1 5 || fail "mknod"
                          args=("$TMP/scene.json" --set sources.0.hydrograph=zero.csv); expect=("zero.csv" "character device") ;;
  hydrograph_folder)      mkdir "$TMP/h.csv"; args=("$TMP/scene.json" --set sources.0.hydrograph=h.csv); expect=("h.csv" "folder") ;;
  deep_scene)             python3 -c "import sys; sys.stdout.write('{\"terrain\":' + '['*100000 + ']'*100000 + '}')" > "$TMP/deep.json"
                          args=("$TMP/deep.json"); expect=("deep.json" "nested deeper") ;;
  huge_scene)             python3 -c "import sys; sys.stdout.write('{\"description\":\"' + 'x'*(5<<20) + '\"}')" > "$TMP/big.json"
                          args=("$TMP/big.json"); expect=("big.json" "MiB") ;;
  # ---- numbers ----
  seconds_nan)            args=("$TMP/scene.json" --seconds nan); expect=("--seconds" "finite") ;;
  seconds_huge)           args=("$TMP/scene.json" --seconds 1e300); expect=("--seconds" "1e+12") ;;
  time_seconds_huge)      args=("$TMP/scene.json" --set time.seconds=1e300); expect=("time.seconds" "1e+300") ;;
  wet_depth_nan)          args=("$TMP/scene.json" --wet-depth nan --max-depth "$TMP/out/d.tif"); expect=("--wet-depth" "finite") ;;
  rest_density_huge)      args=("$TMP/scene.json" --set fluid.rest_density=1e300); expect=("fluid.rest_density" "1e+300") ;;
  max_dt_huge)            args=("$TMP/scene.json" --set time.max_dt=1e308); expect=("time.max_dt" "3600") ;;
  radius_tiny)            args=("$TMP/scene.json" --set fluid.particle_radius=1e-300); expect=("fluid.particle_radius") ;;
  dem_pixel_tiny)         { echo "ncols 5"; echo "nrows 5"; echo "xllcorner 0"; echo "yllcorner 0"; echo "cellsize 1e-9";
                            for r in 1 2 3 4 5; do echo "1 2 3 4 5"; done; } > "$TMP/tiny.asc"
                          args=("$TMP/tiny.asc"); expect=("tiny.asc" "cells are 1e-09") ;;
  dem_pixel_huge)         { echo "ncols 5"; echo "nrows 5"; echo "xllcorner 0"; echo "yllcorner 0"; echo "cellsize 1e7";
                            for r in 1 2 3 4 5; do echo "1 2 3 4 5"; done; } > "$TMP/huge.asc"
                          args=("$TMP/huge.asc"); expect=("huge.asc" "1e+07") ;;
  # ---- a full disk: each output's write fails (a file-size limit of 0, or 2 KiB mid-file) ----
  full_disk|full_disk_mid_file) quick=2 ;;
  # ---- signals: every output written for the time reached ----
  sigint_mid_run|sigterm_mid_run|sigint_twice|sigkill_checkpoint) quick=0 ;;
  *) echo "unknown case $CASE"; exit 1 ;;
esac

check_common() {
    sums > "$TMP/sums.after"
    diff "$TMP/sums.before" "$TMP/sums.after" >/dev/null || { diff "$TMP/sums.before" "$TMP/sums.after"; fail "an input changed"; }
    if find "$TMP" -name '*.partial' | grep -q .; then find "$TMP" -name '*.partial'; fail "a .partial file was left"; fi
    ! grep -qiE "terminate|abort|core dumped|segmentation|runtime error|AddressSanitizer" "$TMP/err" || fail "crash text"
}

if [ "$quick" -eq 1 ]; then
    t0=$(date +%s%N)
    (cd "$TMP" && timeout 20 "$EXE" "${args[@]}" --headless >"$TMP/out.txt" 2>"$TMP/err" </dev/null)
    rc=$?
    ms=$(( ($(date +%s%N) - t0) / 1000000 ))
    echo "gisfluid ${args[*]} -> exit $rc in $ms ms"; echo "stderr:"; cat "$TMP/err"
    [ "$rc" -ne 124 ] || fail "it hung (killed after 20 s)"
    [ "$rc" -eq "$expect_rc" ] || fail "expected exit $expect_rc, got $rc"
    for e in "${expect[@]}"; do grep -qF -- "$e" "$TMP/err" || fail "message does not name '$e'"; done
    lines=$(grep -c . "$TMP/err")
    [ "$lines" -le 2 ] || fail "$lines lines on stderr, expected one message"
    grep -q ", method " "$TMP/err" && fail "the run started before the message"
    # nothing written: no output file appeared (the inputs, the fixtures and made nodes excepted)
    [ -z "$(ls -A "$TMP/out")" ] || fail "an output was written: $(ls "$TMP/out")"
    case "$CASE" in
      stats_device) [ -c "$TMP/full.json" ] || fail "the device node was replaced" ;;
      timeseries_fifo) [ -p "$TMP/out.csv" ] || fail "the FIFO was replaced" ;;
      deep_scene) [ "$ms" -lt 5000 ] || fail "the deep scene took $ms ms to refuse" ;;
    esac
    check_common
    echo "ok"; exit 0
fi

# ---- a full disk ----
# A file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored) makes every write past it fail with EFBIG, as
# ENOSPC on a full disk, without needing a disk to fill. Each output is asked for alone; the run
# must end with exit 2 and one message naming the file, and leave neither the file nor a partial.
# Why: a driver that writes through an unchecked stream (GDAL 3.6's GeoJSON) reports no error and
# leaves an empty or cut-short file that looks like a result.
limited_run() {  # limited_run KIB ARGS...: the run's stderr in $TMP/err, its exit code in $rc
    local kib="$1"; shift
    # stderr through a pipe: a regular file would be under the limit too
    local err
    err=$( (cd "$TMP" && trap '' XFSZ && ulimit -f "$kib" && exec timeout 60 "$EXE" "$@" --headless -q) \
           2>&1 >/dev/null </dev/null; echo "rc=$?")
    rc="${err##*rc=}"; printf '%s' "${err%rc=*}" > "$TMP/err"
}
expect_refused() {  # expect_refused PATH: exit 2, one message naming PATH, PATH not written
    echo "-> exit $rc; stderr:"; cat "$TMP/err"
    [ "$rc" -eq 2 ] || fail "expected exit 2, got $rc"
    grep -qF -- "$1" "$TMP/err" || fail "the message does not name $1"
    [ "$(grep -c . "$TMP/err")" -eq 1 ] || fail "expected one message"
    [ "$(wc -c < "$TMP/err")" -lt 400 ] || fail "the message is $(wc -c < "$TMP/err") characters, not one readable line"
    [ ! -e "$1" ] || fail "$1 was left: $(ls -la "$1")"
    check_common
}
if [ "$quick" -eq 2 ]; then
    if [ "$CASE" = full_disk ]; then
        # the file size ulimit is inherited by the run only; the test's own files are written after it
        for out in out/depth.tif out/extent.geojson out/extent.gpkg out/ts.csv out/stats.json out/p.ply \
                   out/p.vtk out/m.obj out/m.ply out/shot.png out/gauges.csv; do
            case "$out" in
              *depth.tif) a=(--max-depth "$TMP/$out") ;;  *extent*) a=(--extent "$TMP/$out") ;;
              *ts.csv) a=(--timeseries "$TMP/$out") ;;     *stats.json) a=(--stats "$TMP/$out") ;;
              *p.ply|*p.vtk) a=(--export-particles "$TMP/$out") ;; *m.obj|*m.ply) a=(--export-mesh "$TMP/$out") ;;
              *shot.png) a=(--screenshot "$TMP/$out" --width 64 --height 64) ;;
              *gauges.csv) a=(--gauge "$SRCXY,release" --gauge-series "$TMP/$out") ;;
            esac
            echo "== ${a[*]} on a full disk"
            limited_run 0 "$TMP/scene.json" --frames 40 "${a[@]}"
            expect_refused "$TMP/$out"
            [ -z "$(ls -A "$TMP/out")" ] || fail "an output was written: $(ls "$TMP/out")"
        done
    else
        # the flood extent as GeoJSON, cut short at 2 KiB: the bundled Jacksboro flood's extent
        # after 200 frames is about 4 KiB
        cp "$SRC/data/scenes/jacksboro_utm.json" "$TMP/jacksboro.json"
        sed -i "s#\"[^\"]*jacksboro_utm16n_90m.tif\"#\"dem.tif\"#" "$TMP/jacksboro.json"
        grep -q '"dem.tif"' "$TMP/jacksboro.json" || fail "the bundled scene's DEM path was not found"
        (cd "$TMP" && "$EXE" jacksboro.json --headless -q --frames 200 --extent "$TMP/whole.geojson") || fail "the unlimited run"
        size=$(stat -c %s "$TMP/whole.geojson"); rm -f "$TMP/whole.geojson"
        [ "$size" -gt 2048 ] || fail "the unlimited extent is $size bytes, not over the 2 KiB limit"
        echo "== --extent GeoJSON of $size bytes, limited to 2 KiB"
        limited_run 2 "$TMP/jacksboro.json" --frames 200 --extent "$TMP/out/extent.geojson"
        expect_refused "$TMP/out/extent.geojson"
    fi
    echo "ok"; exit 0
fi

# ---- signals ----
long_args=("$TMP/scene.json" --headless --frames 100000 --set fluid.particle_radius=6
           --max-depth "$TMP/out/depth.tif" --arrival "$TMP/out/arrival.tif" --timeseries "$TMP/out/ts.csv"
           --extent "$TMP/out/extent.gpkg" --gauge "$SRCXY,release" --gauge-series "$TMP/out/gauges.csv"
           --export-particles "$TMP/out/p.vtk" --stats "$TMP/out/stats.json" --checkpoint-every 4)
"$EXE" "${long_args[@]}" >"$TMP/out.txt" 2>"$TMP/err" </dev/null &
pid=$!
# the run is in its loop once the first checkpoint is on disk
for _ in $(seq 1 600); do [ -f "$TMP/out/ts.csv" ] && break; kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
[ -f "$TMP/out/ts.csv" ] || { cat "$TMP/err"; fail "no checkpoint within 60 s"; }
sleep 1
case "$CASE" in
  sigint_mid_run)     kill -INT "$pid"; want=130 ;;
  sigterm_mid_run)    kill -TERM "$pid"; want=143 ;;
  sigint_twice)       kill -INT "$pid"; kill -INT "$pid"; want=130 ;;
  sigkill_checkpoint) rows_before=$(wc -l < "$TMP/out/ts.csv"); sleep 2; kill -KILL "$pid"; want=137 ;;
esac
for _ in $(seq 1 600); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; fail "still running 60 s after the signal"; }
wait "$pid"; rc=$?
echo "exit $rc"; echo "stderr:"; cat "$TMP/err"; echo "stdout:"; cat "$TMP/out.txt"
[ "$rc" -eq "$want" ] || fail "expected exit $want, got $rc"
raster_ok() {  # the raster opens in GDAL, on the DEM's grid
    gdalinfo -json "$1" > "$TMP/info.json" 2>/dev/null || fail "$1 does not open in GDAL"
    gdalinfo -json "$DEM" > "$TMP/dem.json" 2>/dev/null
    python3 -c "import json; a=json.load(open('$TMP/info.json')); b=json.load(open('$TMP/dem.json')); assert a['size']==b['size'], a['size']" \
        || fail "$1 is not on the DEM's grid"
}
if [ "$CASE" = sigkill_checkpoint ]; then
    # a SIGKILL leaves the last checkpoint: the rasters and the time series of a frame reached
    raster_ok "$TMP/out/depth.tif"; raster_ok "$TMP/out/arrival.tif"
    ogrinfo -ro -so "$TMP/out/extent.gpkg" flood_extent >/dev/null 2>&1 || fail "the checkpointed extent does not open"
    rows=$(wc -l < "$TMP/out/ts.csv")
    [ "$rows" -ge 5 ] || fail "the checkpointed time series has $rows lines"
    [ "$(wc -l < "$TMP/out/gauges.csv")" -eq "$rows" ] || fail "the checkpointed gauge series is not the time series' frames"
    gdalinfo -stats "$TMP/out/depth.tif" 2>/dev/null | grep -q "STATISTICS_MAXIMUM=[1-9]" || fail "the checkpointed depth is dry"
    rm -f "$TMP/out/depth.tif.aux.xml"
    find "$TMP" -name '*.partial' -delete  # a SIGKILL mid-write can leave one; the checkpoint itself is whole
    check_common; echo "ok"; exit 0
fi
if [ "$CASE" = sigint_twice ]; then
    # the second signal ends at once: whatever was written is whole, nothing half-written is left
    check_common; echo "ok"; exit 0
fi
raster_ok "$TMP/out/depth.tif"; raster_ok "$TMP/out/arrival.tif"
[ -s "$TMP/out/p.vtk" ] || fail "no particle export"
# the flooded extent of the time reached: a whole GeoPackage that GDAL opens, saying that time
ogrinfo -ro -so "$TMP/out/extent.gpkg" flood_extent >"$TMP/extent.txt" 2>&1 || { cat "$TMP/extent.txt"; fail "the extent does not open"; }
grep -q "up to t = " "$TMP/extent.txt" || fail "the extent's description does not give the time reached"
python3 - "$TMP/out/stats.json" "$TMP/out/ts.csv" "$CASE" "$TMP/out/gauges.csv" <<'PY' || fail "stats / time series"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["interrupted"] is True, s.get("interrupted")
assert s["interrupted_by"] == ("SIGINT" if sys.argv[3] == "sigint_mid_run" else "SIGTERM"), s["interrupted_by"]
assert s["sim_time_s"] > 0 and abs(s["interrupted_at_s"] - s["sim_time_s"]) < 1e-9
assert s["frames"] < 100000 and s["steps"] > 0
rows = open(sys.argv[2]).read().strip().splitlines()
last_t = float(rows[-1].split(",")[0])
# the time series ends at the time reached
assert abs(last_t - s["sim_time_s"]) < 1e-6, (last_t, s["sim_time_s"])
# and so does the gauges' series, the release's gauge wet
gauges = open(sys.argv[4]).read().strip().splitlines()
assert gauges[0].startswith("time_s,release depth_m"), gauges[0]
assert abs(float(gauges[-1].split(",")[0]) - s["sim_time_s"]) < 1e-6, gauges[-1]
assert s["gauges"][0]["max_depth_m"] > 0, s["gauges"]
print("interrupted at", s["sim_time_s"], "s after", s["frames"], "frames;", len(rows) - 1, "rows")
PY
grep -q "interrupted at t = " "$TMP/out.txt" || fail "the summary does not say 'interrupted at t = '"
gdalinfo "$TMP/out/depth.tif" | grep -q "up to t = " || fail "the raster's description does not give the time reached"
rm -f "$TMP/out/"*.aux.xml
check_common
echo "ok"
