#!/usr/bin/env bash
# GIS outputs from the command line (issue 6): --max-depth / --arrival / --max-speed GeoTIFFs on
# the DEM's grid (size, geotransform and CRS read back with gdalinfo -json), wet at the source and
# dry far away, --timeseries, --export-particles / --export-mesh (--every N), --region,
# --source-lonlat, --sources (a GIS layer of points, in another CRS), --gauge-series, --extent (the flooded extent as polygons, read back with ogrinfo), and bad
# output paths (exit 2, the path named, nothing left behind).
# usage: gis_outputs.sh CASE GISFLUID SOURCE_DIR BINARY_DIR      (CASE "all" runs every case)
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"; BIN="$4"
CASES="utm_rasters geographic_lonlat region_crop exports_every degrees_vs_metres bad_output_folder
       bad_output_extension region_outside lonlat_bad flood_extent sources_layer gauges"
if [ "$CASE" = all ]; then
    fails=0
    for c in $CASES; do
        if bash "$0" "$c" "$EXE" "$SRC" "$BIN" >"/tmp/gis_outputs_$$.log" 2>&1; then echo "ok   $c"
        else echo "FAIL $c"; cat "/tmp/gis_outputs_$$.log"; fails=$((fails + 1)); fi
    done
    rm -f "/tmp/gis_outputs_$$.log"
    [ "$fails" -eq 0 ]; exit
fi
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
cd "$SRC"
UTM=data/jacksboro_utm16n_90m.tif
GEO=data/jacksboro_fault_dem_wgs84.tif
fail() { echo "FAIL: $*"; exit 1; }
run_ok() {  # run_ok ARGS...: exit 0 expected
    timeout 280 "$EXE" "$@" --headless -q >"$TMP/out" 2>"$TMP/err" </dev/null
    local rc=$?
    cat "$TMP/err"
    [ "$rc" -eq 0 ] || fail "exit $rc for: $*"
}
run_bad() {  # run_bad EXPECT ARGS...: exit 2 and EXPECT named on stderr
    local expect="$1"; shift
    timeout 120 "$EXE" "$@" --headless >"$TMP/out" 2>"$TMP/err" </dev/null
    local rc=$?
    echo "stderr:"; cat "$TMP/err"
    [ "$rc" -eq 2 ] || fail "expected exit 2, got $rc"
    grep -qF -- "$expect" "$TMP/err" || fail "message does not name '$expect'"
    ! grep -qiE "terminate|abort|core dumped|segmentation" "$TMP/err" || fail "crash text"
}
# same_grid OUT.tif IN.tif [NX NY GT0 GT3]: same size, geotransform and CRS as the input (or the given crop)
same_grid() {
    gdalinfo -json "$1" >"$TMP/a.json" 2>/dev/null || fail "$1 does not open in GDAL"
    gdalinfo -json "$2" >"$TMP/b.json" 2>/dev/null || fail "$2 does not open in GDAL"
    python3 - "$TMP/a.json" "$TMP/b.json" "${@:3}" <<'PY' || fail "$1 is not on the grid of $2"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2])); crop = sys.argv[3:]
size = [int(crop[0]), int(crop[1])] if crop else b["size"]
gt = list(b["geoTransform"])
if crop: gt[0], gt[3] = float(crop[2]), float(crop[3])
assert a["size"] == size, "size %s, expected %s" % (a["size"], size)
for x, y in zip(a["geoTransform"], gt):
    assert abs(x - y) <= 1e-9 * max(1.0, abs(y)), "geotransform %s, expected %s" % (a["geoTransform"], gt)
wa = a.get("coordinateSystem", {}).get("wkt", ""); wb = b.get("coordinateSystem", {}).get("wkt", "")
assert wa and wa == wb, "CRS differs:\n%s\n%s" % (wa[:200], wb[:200])
band = a["bands"][0]
assert band.get("noDataValue") == -9999, "nodata %s" % band.get("noDataValue")
assert band["type"] == "Float32"
print("grid ok:", a["size"], a["geoTransform"])
PY
}
value_at() { gdallocationinfo -valonly -geoloc "$1" "$2" "$3" 2>/dev/null; }
no_leftovers() { ! ls "$TMP" | grep -q '\.partial' || fail "a .partial file was left"; }

case "$CASE" in
  utm_rasters)
    # A projected DEM with zero-filled (sea-like) corners read as nodata.
    run_ok "$UTM" --set terrain.nodata=0 --source 745834,4051181,20000 --frames 60 --set time.frame_dt=0.25 \
        --max-depth "$TMP/depth.tif" --arrival "$TMP/arrival.tif" --max-speed "$TMP/speed.tif" --max-dv "$TMP/dv.tif" \
        --timeseries "$TMP/ts.csv" --stats "$TMP/rasters_stats.json"
    for f in depth arrival speed dv; do same_grid "$TMP/$f.tif" "$UTM"; done
    # the recording's time is its own stage, outside the step's
    python3 -c "import json,sys; st=json.load(open(sys.argv[1]))['stage_ms']; assert st['results'] > 0, st" \
        "$TMP/rasters_stats.json" || fail "stage_ms.results is 0 for a run that records rasters"
    d=$(value_at "$TMP/depth.tif" 745834 4051181); a=$(value_at "$TMP/arrival.tif" 745834 4051181)
    echo "at the source: depth $d m, arrival $a s"
    python3 -c "import sys; d,a=float(sys.argv[1]),float(sys.argv[2]); assert d>0 and 0<=a<=15, (d,a)" "$d" "$a" || fail "not wet at the source"
    # the depth-velocity product: somewhere along the flow, and never above depth x speed
    for f in depth speed dv; do gdal_translate -q -of AAIGrid "$TMP/$f.tif" "$TMP/$f.asc" || fail "gdal_translate $f"; done
    python3 - "$TMP/depth.asc" "$TMP/speed.asc" "$TMP/dv.asc" <<'PY' || fail "max-dv"
import sys
def grid(path):  # an Esri ASCII grid: 6 header lines (nodata included), then the rows
    lines = open(path).read().split("\n")
    body = [l for l in lines if l.strip() and not l.split()[0][0].isalpha()]
    return [float(v) for l in body for v in l.split()]
d, s, dv = (grid(p) for p in sys.argv[1:])
assert len(d) == len(s) == len(dv) > 0
cells = [(a, b, c) for a, b, c in zip(d, s, dv) if a != -9999]
assert all(0 <= c <= a * b * (1 + 1e-6) + 1e-9 for a, b, c in cells), "d v above depth x speed"
top = max(c for _, _, c in cells)
assert top > 0, "no cell with a depth-velocity product"
print("max d v %.3g m^2/s over %d cells" % (top, sum(1 for _, _, c in cells if c > 0)))
PY
    # A zero-filled corner of the reprojection (DEM nodata): nodata in every raster.
    for f in depth arrival speed dv; do
        v=$(gdallocationinfo -valonly "$TMP/$f.tif" 3 3); [ "$v" = "-9999" ] || fail "$f at the DEM's nodata corner is $v, expected -9999"
    done
    # Valid land 13 to 16 km from the source: dry (depth 0, speed 0) and never wet (arrival nodata).
    for px in "172 20" "20 180"; do
        fd=$(gdallocationinfo -valonly "$TMP/depth.tif" $px); fa=$(gdallocationinfo -valonly "$TMP/arrival.tif" $px)
        fs=$(gdallocationinfo -valonly "$TMP/speed.tif" $px)
        echo "pixel $px: depth $fd, arrival $fa, speed $fs"
        [ "$fd" = "0" ] && [ "$fs" = "0" ] || fail "wet far from the source at pixel $px ($fd)"
        [ "$fa" = "-9999" ] || fail "arrival far from the source is $fa, expected nodata"
    done
    head -1 "$TMP/ts.csv" | grep -qx "time_s,particles,water_volume_m3,wetted_area_m2,inflow_volume_m3,outflow_volume_m3" || fail "timeseries header"
    [ "$(wc -l < "$TMP/ts.csv")" -ge 61 ] || fail "timeseries rows"
    no_leftovers ;;
  geographic_lonlat)
    # A DEM in degrees, the source as lon,lat: the rasters are written back in degrees.
    run_ok "$GEO" --source-lonlat=-84.2526,36.5745,20000 --frames 60 --set time.frame_dt=0.25 --max-depth "$TMP/depth.tif" --arrival "$TMP/arrival.tif"
    same_grid "$TMP/depth.tif" "$GEO"; same_grid "$TMP/arrival.tif" "$GEO"
    d=$(value_at "$TMP/depth.tif" -84.2526 36.5745); echo "depth at the source $d"
    python3 -c "import sys; assert float(sys.argv[1]) > 0" "$d" || fail "dry at the source"
    fa=$(value_at "$TMP/arrival.tif" -84.40 36.72); [ "$fa" = "-9999" ] || fail "arrival far away $fa" ;;
  region_crop)
    # 40 x 30 cells of the UTM DEM around the source.
    gt=$(gdalinfo -json "$UTM" | python3 -c "import json,sys; g=json.load(sys.stdin)['geoTransform']; print(*g)")
    read -r g0 g1 g2 g3 g4 g5 <<<"$gt"
    read -r c0 r0 <<<"$(python3 -c "print(int((745834-$g0)/$g1)-20, int((4051181-$g3)/$g5)-15)")"
    box=$(python3 -c "g0,g1,g3,g5=$g0,$g1,$g3,$g5; c0,r0=$c0,$r0; print('%.6f,%.6f,%.6f,%.6f'%(g0+(c0+0.01)*g1, g3+(r0+29.99)*g5, g0+(c0+39.99)*g1, g3+(r0+0.01)*g5))")
    echo "region $box (pixels $c0.. x $r0..)"
    run_ok "$UTM" --region "$box" --source 745834,4051181,5000 --frames 30 --max-depth "$TMP/depth.tif"
    same_grid "$TMP/depth.tif" "$UTM" 40 30 "$(python3 -c "print($g0+$c0*$g1)")" "$(python3 -c "print($g3+$r0*$g5)")" ;;
  exports_every)
    run_ok "$UTM" --source 745834,4051181,20000 --frames 60 --set time.frame_dt=0.25 --every 30 \
        --export-particles "$TMP/p.vtk" --export-mesh "$TMP/m.obj"
    for f in p_000030.vtk p_000060.vtk m_000030.obj m_000060.obj; do [ -s "$TMP/$f" ] || fail "no $f"; done
    head -1 "$TMP/p_000060.vtk" | grep -q "# vtk DataFile Version" || fail "not a VTK file"
    n=$(grep -a -m1 "^POINTS " "$TMP/p_000060.vtk" | awk '{print $2}'); [ "${n:-0}" -gt 0 ] || fail "no points"
    v=$(grep -c "^v " "$TMP/m_000060.obj"); f=$(grep -c "^f " "$TMP/m_000060.obj")
    echo "particles $n, mesh $v vertices $f triangles"; [ "$f" -gt 0 ] || fail "empty mesh"
    run_ok "$UTM" --source 745834,4051181,20000 --frames 20 --export-particles "$TMP/end.ply" --export-mesh "$TMP/end.ply.obj"
    head -3 "$TMP/end.ply" | grep -q "format binary_little_endian 1.0" || fail "not a PLY" ;;
  degrees_vs_metres)
    # The same release from the DEM in degrees and from its UTM twin: the wetted areas, averaged
    # over 25-50 s (the first seconds, a jet over a few cells, are not comparable), within 10 %.
    # The last frame alone is a count of 15-19 cells of a stream that breaks into droplets:
    # under CFL numbers 0.34-0.44 its ratio read 0.80-1.01 (and 0.76-0.95 with another warm
    # start), where the mean over the second half read 1.00-1.05 (1.00-1.07). A wrong
    # degrees-to-metres scale (cos 36.5° = 0.80) moves it by 20 % or more.
    common=(--source-lonlat=-84.2526,36.5745,20000 --frames 200 --set time.frame_dt=0.25 --set fluid.particle_radius=4.5)
    run_ok "$GEO" "${common[@]}" --timeseries "$TMP/geo.csv"
    run_ok "$UTM" "${common[@]}" --set terrain.nodata=0 --timeseries "$TMP/utm.csv"
    python3 - "$TMP/geo.csv" "$TMP/utm.csv" <<'PY' || fail "mean wetted areas differ by more than 10 %"
import csv, sys
def mean_area(path):
    rows = list(csv.DictReader(open(path)))
    late = [float(r["wetted_area_m2"]) for r in rows if float(r["time_s"]) >= 25.0]
    assert len(late) >= 50, "%s: %d rows after 25 s" % (path, len(late))
    return sum(late) / len(late)
a, b = mean_area(sys.argv[1]), mean_area(sys.argv[2])
print("wetted area, mean over 25-50 s: degrees %.0f m^2, metres %.0f m^2, ratio %.3f" % (a, b, a / b))
assert a > 0 and b > 0 and abs(a - b) <= 0.10 * max(a, b)
PY
    ;;
  bad_output_folder)
    run_bad "$TMP/no/such/dir/depth.tif" "$UTM" --source 745834,4051181 --frames 1 --max-depth "$TMP/no/such/dir/depth.tif"
    run_bad "/proc/gisfluid_ts.csv" "$UTM" --source 745834,4051181 --frames 1 --timeseries /proc/gisfluid_ts.csv
    ls -A "$TMP" | grep -vqE '^(out|err)$' && fail "an output was left: $(ls -A "$TMP")"; true ;;
  bad_output_extension)
    run_bad "depth.png" "$UTM" --source 745834,4051181 --frames 1 --max-depth "$TMP/depth.png"
    run_bad "p.obj" "$UTM" --source 745834,4051181 --frames 1 --export-particles "$TMP/p.obj" ;;
  region_outside)
    run_bad "--region" "$UTM" --region 0,0,100,100 --frames 1
    run_bad "--region 1,2,3" "$UTM" --region 1,2,3 --frames 1 ;;
  lonlat_bad)
    run_bad "--source-lonlat -84.2526" "$UTM" --source-lonlat=-84.2526 --frames 1
    run_bad "--source-lonlat 10,45" "$UTM" --source-lonlat 10,45 --frames 1 ;;
  sources_layer)
    # --sources: a GeoJSON layer in WGS84 (OGC CRS84) on the UTM DEM. Each point is a source
    # where PROJ puts it (gdaltransform of the bundled scene's release point), with its fields'
    # discharge and end; --no-source keeps them (they are the command line's); a layer of lines,
    # a raster and the layer as an output are refused (exit 2) naming the file, and the layer is
    # left as it was.
    read -r LON LAT _ < <(echo "745834 4051181" | gdaltransform -s_srs EPSG:32616 -t_srs EPSG:4326 -output_xy 2>/dev/null ||
                          echo "745834 4051181" | gdaltransform -s_srs EPSG:32616 -t_srs OGC:CRS84)
    [ -n "${LAT:-}" ] || fail "gdaltransform gave nothing"
    cat > "$TMP/inflows.geojson" <<JSON
{ "type": "FeatureCollection",
  "crs": { "type": "name", "properties": { "name": "urn:ogc:def:crs:OGC:1.3:CRS84" } },
  "features": [
    { "type": "Feature", "properties": { "name": "ridge", "discharge": 20000, "end": 30 },
      "geometry": { "type": "Point", "coordinates": [$LON, $LAT] } },
    { "type": "Feature", "properties": { "name": "creek", "Q": 5000 },
      "geometry": { "type": "Point", "coordinates": [-84.20, 36.60] } } ] }
JSON
    before=$(md5sum "$TMP/inflows.geojson")
    run_ok "$UTM" --set terrain.nodata=0 --no-source --sources "$TMP/inflows.geojson" --frames 160 --set time.frame_dt=0.25 \
        --stats "$TMP/layer_stats.json"
    python3 - "$TMP/layer_stats.json" <<'PY' || fail "the layer's sources"
import json, sys
s = json.load(open(sys.argv[1]))
src = s["sources"]
assert len(src) == 2, src
r, c = src
assert abs(r["x"] - 745834) < 0.01 and abs(r["y"] - 4051181) < 0.01, (r["x"], r["y"])
assert r["discharge_m3_s"] == 20000 and c["discharge_m3_s"] == 5000, src
particle = (2 * s["particle_radius_m"]) ** 3
assert abs(r["emitted_volume_m3"] - 20000 * 30) <= 0.5 * particle, r  # its end at 30 s
assert abs(c["emitted_volume_m3"] - 5000 * 40) <= 0.5 * particle, c
assert 750000 < c["x"] < 751000 and 4053000 < c["y"] < 4055000, (c["x"], c["y"])
print("sources from the layer:", [(round(x["x"], 2), round(x["y"], 2), x["discharge_m3_s"], round(x["emitted_volume_m3"])) for x in src])
PY
    [ "$(md5sum "$TMP/inflows.geojson")" = "$before" ] || fail "the layer was changed"
    # a --region holding the ridge's point and not the creek's: the creek is left out with a note
    # (a layer often covers more than the DEM read); a region holding neither refuses the layer
    run_ok "$UTM" --set terrain.nodata=0 --no-source --sources "$TMP/inflows.geojson" --region 744000,4049000,748000,4053000 \
        --frames 2 --stats "$TMP/region_stats.json"
    python3 - "$TMP/region_stats.json" <<'PY' || fail "the layer's sources over a region"
import json, sys
s = json.load(open(sys.argv[1]))
assert len(s["sources"]) == 1 and abs(s["sources"][0]["x"] - 745834) < 0.01, s["sources"]
left = [n for n in s["notes"] if "1 of its 2 points lies off the DEM" in n and "feature 1" in n]
assert left, s["notes"]
print("over the region:", left[0])
PY
    run_bad "none of its 2 points lies on the DEM" "$UTM" --set terrain.nodata=0 --sources "$TMP/inflows.geojson" \
        --region 735000,4040000,738000,4043000 --frames 1
    printf '{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[-84.25,36.57],[-84.2,36.6]]}}]}' \
        > "$TMP/line.geojson"
    run_bad "--sources $TMP/line.geojson feature 0: is a Line String, not a point" "$UTM" --sources "$TMP/line.geojson" --frames 1
    run_bad "--sources $UTM: cannot be read as GIS vector data" "$UTM" --sources "$UTM" --frames 1
    # a missing file is named as missing (OGR alone says "not a vector format"), a name GDAL
    # cannot reach too (a /vsicurl/ one on this offline machine)
    run_bad "--sources $TMP/missing.geojson: no such file" "$UTM" --sources "$TMP/missing.geojson" --frames 1
    run_bad "--gauges /vsicurl/http://example.com/g.geojson: no such file" "$UTM" \
        --gauges /vsicurl/http://example.com/g.geojson --gauge-series "$TMP/g.csv" --frames 1
    run_bad "$TMP/inflows.geojson" "$UTM" --sources "$TMP/inflows.geojson" --extent "$TMP/inflows.geojson" --frames 1
    grep -q "input" "$TMP/err" || fail "the layer as --extent was not refused as an input"
    [ "$(md5sum "$TMP/inflows.geojson")" = "$before" ] || fail "the layer was overwritten"
    run_bad "--sources $TMP/inflows.geojson: a layer of points needs a DEM" data/scenes/dam_break_box.json --sources "$TMP/inflows.geojson" --frames 1
    echo "sources layer: ok" ;;

  gauges)
    # --gauge / --gauges and --gauge-series on the bundled Jacksboro flood: gauges at the deepest
    # wet cell of a first run and at one of its shallowest, and one from a WGS84 layer at the
    # release. Each gauge's column is its cell's record: its peak is the --max-depth raster's
    # value there (read by gdallocationinfo), its first time over the wet depth the --arrival
    # raster's, its level the ground plus the depth; --stats gauges says the same. Bad gauges
    # exit 2 naming them.
    S=data/scenes/jacksboro_utm.json
    run_ok "$S" --max-depth "$TMP/first.tif"
    gdal_translate -q -of AAIGrid "$TMP/first.tif" "$TMP/first.asc" || fail "gdal_translate"
    read -r DEEP SHALLOW < <(python3 - "$TMP/first.asc" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
head = {l.split()[0].lower(): float(l.split()[1]) for l in lines[:6] if l.strip() and l.split()[0][0].isalpha()}
body = [l.split() for l in lines if l.strip() and not l.split()[0][0].isalpha()]
x0, y0, cs, nd = head["xllcorner"], head["yllcorner"], head["cellsize"], head.get("nodata_value", -9999)
rows = len(body)
# wet: over the default wet depth (half of r = 4.5 m) with a margin
wet = sorted((float(v), c, r) for r, l in enumerate(body) for c, v in enumerate(l) if float(v) != nd and float(v) > 3.0)
at = lambda c, r: "%.3f,%.3f" % (x0 + (c + 0.5) * cs, y0 + (rows - r - 0.5) * cs)
print(at(wet[-1][1], wet[-1][2]), at(wet[0][1], wet[0][2]))
PY
)
    [ -n "${SHALLOW:-}" ] || fail "no wet cells in the first run"
    read -r LON LAT _ < <(echo "745834 4051181" | gdaltransform -s_srs EPSG:32616 -t_srs EPSG:4326 -output_xy 2>/dev/null)
    printf '{"type":"FeatureCollection","crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:OGC:1.3:CRS84"}},"features":[{"type":"Feature","properties":{"name":"release"},"geometry":{"type":"Point","coordinates":[%s,%s]}}]}' \
        "$LON" "$LAT" > "$TMP/gauges.geojson"
    run_ok "$S" --gauge "$DEEP,deep" --gauge "$SHALLOW,shallow" --gauges "$TMP/gauges.geojson" \
        --gauge-series "$TMP/gauges.csv" --max-depth "$TMP/md.tif" --arrival "$TMP/arr.tif" --stats "$TMP/g_stats.json"
    head -2 "$TMP/gauges.csv"
    for k in DEEP SHALLOW; do
      read -r X Y < <(echo "${!k}" | tr , ' ')
      echo "$k $X $Y $(gdallocationinfo -valonly -geoloc "$TMP/md.tif" "$X" "$Y") $(gdallocationinfo -valonly -geoloc "$TMP/arr.tif" "$X" "$Y")"
    done > "$TMP/at.txt"
    echo "release 745834 4051181 $(gdallocationinfo -valonly -geoloc "$TMP/md.tif" 745834 4051181) $(gdallocationinfo -valonly -geoloc "$TMP/arr.tif" 745834 4051181)" >> "$TMP/at.txt"
    cat "$TMP/at.txt"
    python3 - "$TMP/gauges.csv" "$TMP/at.txt" "$TMP/g_stats.json" <<'PY' || fail "the gauges' series are not their cells' record"
import csv, json, sys
rows = list(csv.reader(open(sys.argv[1])))
head, body = rows[0], [[float(v) for v in r] for r in rows[1:]]
assert head[:4] == ["time_s", "deep depth_m", "deep level_m", "deep speed_m_s"], head
assert head[6] == "shallow speed_m_s" and head[7] == "release depth_m", head
stats = json.load(open(sys.argv[3]))
wet_depth = 0.5 * stats["particle_radius_m"]
raster = [l.split() for l in open(sys.argv[2])]
for k, (name, x, y, peak_r, arr_r) in enumerate(raster):
    d = [r[1 + 3 * k] for r in body]
    level = [r[2 + 3 * k] for r in body]
    g = stats["gauges"][k]
    peak = max(d)
    first = next((r[0] for r, v in zip(body, d) if v >= wet_depth), None)
    print("%s: peak %.4f m (raster %s), first wet %s s (raster %s), ground %.1f m" % (g["name"], peak, peak_r, first, arr_r, g["ground_m"]))
    assert abs(peak - float(peak_r)) <= 1e-4 * max(1.0, peak), (name, peak, peak_r)
    assert abs(g["max_depth_m"] - peak) <= 1e-4 * max(1.0, peak), (g, peak)
    if first is None:  # never over the wet depth: no arrival either
        assert float(arr_r) == -9999 and g["first_wet_s"] is None, (name, arr_r, g)
    else:
        assert abs(first - float(arr_r)) < 1e-6 and abs(g["first_wet_s"] - first) < 1e-6, (name, first, arr_r)
    assert all(abs(lv - (g["ground_m"] + dv)) < 1e-3 for lv, dv in zip(level, d)), name
assert len(body) == stats["frames"] + 1, (len(body), stats["frames"])  # frame 0 and every frame
assert stats["gauges"][0]["max_depth_m"] > stats["gauges"][1]["max_depth_m"] > 0
PY
    timeout 60 "$EXE" "$S" --headless --frames 40 --gauge "$DEEP,deep" --gauge-series "$TMP/summary.csv" >"$TMP/summary.out" 2>&1 </dev/null ||
      fail "the summary run failed"
    # scripts/plot_gauges.py draws the series' hydrographs; anything else it refuses, exit 2
    # (Debian's python3 with python3-matplotlib, which scripts/deps.sh installs; a python3 of
    # another installation first on PATH may lack it)
    PLOT_PY=python3
    /usr/bin/python3 -c "import matplotlib" 2>/dev/null && PLOT_PY=/usr/bin/python3
    $PLOT_PY "$SRC/scripts/plot_gauges.py" "$TMP/gauges.csv" "$TMP/gauges.png" "test" || fail "plot_gauges.py failed"
    colours=$(python3 "$SRC/tests/render/pngstats.py" info "$TMP/gauges.png" | sed -n 's/.*distinct_colours \([0-9]*\).*/\1/p')
    [ "${colours:-0}" -ge 20 ] || fail "the hydrograph plot is blank ($colours colours)"
    $PLOT_PY "$SRC/scripts/plot_gauges.py" "$TMP/g_stats.json" "$TMP/no.png" 2>"$TMP/plot.err"; rc=$?
    [ "$rc" -eq 2 ] && grep -q "not a gauge series" "$TMP/plot.err" && [ ! -e "$TMP/no.png" ] ||
      fail "plot_gauges.py took a file that is no series (exit $rc)"
    grep -q "gauges: $TMP/summary.csv (1 gauge; deepest deep, [0-9.]* m)" "$TMP/summary.out" ||
      { cat "$TMP/summary.out"; fail "the summary does not name the gauges"; }
    # the scene's own gauges[]: a note without a series, first in it with one
    printf '{"terrain":{"dem":"%s","nodata":0},"sources":[{"x":745834,"y":4051181,"discharge":20000}],"gauges":[{"x":745834,"y":4051181,"name":"release"}],"time":{"frame_dt":0.25,"frames":8}}' \
        "$SRC/$UTM" > "$TMP/gauged.json"
    timeout 60 "$EXE" "$TMP/gauged.json" --headless >"$TMP/gauged.out" 2>&1 </dev/null || fail "the gauged scene failed"
    grep -q "the scene's 1 gauge (gauges\[\]) record nothing: name --gauge-series FILE.csv" "$TMP/gauged.out" ||
      { cat "$TMP/gauged.out"; fail "no note on the scene's unrecorded gauge"; }
    run_ok "$TMP/gauged.json" --gauge "$DEEP,deep" --gauge-series "$TMP/scene_gauges.csv"
    head -1 "$TMP/scene_gauges.csv" | grep -q "^time_s,release depth_m,release level_m,release speed_m_s,deep depth_m," ||
      fail "the scene's gauge is not first in the series: $(head -1 "$TMP/scene_gauges.csv")"
    printf '{"terrain":{"dem":"%s","nodata":0},"gauges":[{"x":10,"y":10}],"time":{"frames":1}}' "$SRC/$UTM" > "$TMP/far.json"
    run_bad "gauges[0]: lies outside the DEM" "$TMP/far.json" --gauge-series "$TMP/x.csv"
    run_bad "--gauge 10,10: lies outside the DEM" "$UTM" --gauge 10,10 --gauge-series "$TMP/x.csv" --frames 1
    run_bad "--gauge-series $TMP/x.csv: no gauge to record" "$UTM" --gauge-series "$TMP/x.csv" --frames 1
    run_bad "no --gauge-series" "$UTM" --gauge 745834,4051181 --frames 1
    run_bad "$TMP/t.csv" "$UTM" --gauge 745834,4051181 --gauge-series "$TMP/t.csv" --timeseries "$TMP/t.csv" --frames 1
    mkfifo "$TMP/pipe.gpkg"
    run_bad "pipe.gpkg" "$UTM" --gauges "$TMP/pipe.gpkg" --gauge-series "$TMP/x.csv" --frames 1
    [ ! -e "$TMP/x.csv" ] && [ ! -e "$TMP/t.csv" ] || fail "a refused run wrote a series"
    echo "gauges: ok" ;;

  flood_extent)
    # --extent as a GeoPackage and as GeoJSON: GDAL's own ogrinfo opens both, the layer is in the
    # DEM's CRS, its polygons hold exactly the cells --arrival marks wet (90 m cells: 8100 m^2
    # each), and their area is their cells'; the DEM or a raster name as --extent is refused.
    run_ok "$UTM" --set terrain.nodata=0 --source 745834,4051181,20000 --frames 60 --set time.frame_dt=0.25 \
        --arrival "$TMP/arrival.tif" --extent "$TMP/extent.gpkg" --stats "$TMP/extent_stats.json"
    run_ok "$UTM" --set terrain.nodata=0 --source 745834,4051181,20000 --frames 60 --set time.frame_dt=0.25 \
        --extent "$TMP/extent.geojson"
    for f in extent.gpkg extent.geojson; do
      ogrinfo -ro -so -al "$TMP/$f" >"$TMP/$f.txt" 2>&1 || fail "ogrinfo cannot open $f"
      grep -q "Layer name: flood_extent" "$TMP/$f.txt" || fail "$f: no flood_extent layer"
      grep -q 'UTM zone 16N' "$TMP/$f.txt" || fail "$f: not in the DEM's CRS"
    done
    gdal_translate -q -of AAIGrid "$TMP/arrival.tif" "$TMP/arrival.asc" || fail "gdal_translate arrival"
    ogrinfo -ro -q -sql "SELECT COUNT(*) AS n, SUM(cells) AS cells, SUM(area_m2) AS area, SUM(ST_Area(geom)) AS geom_area FROM flood_extent" \
      "$TMP/extent.gpkg" >"$TMP/sum.txt" 2>&1 || fail "ogrinfo -sql"
    cat "$TMP/sum.txt"
    python3 - "$TMP/arrival.asc" "$TMP/sum.txt" <<'PY' || fail "the extent is not the wet cells"
import re, sys
lines = open(sys.argv[1]).read().split("\n")
body = [l for l in lines if l.strip() and not l.split()[0][0].isalpha()]
wet = sum(1 for l in body for v in l.split() if float(v) != -9999)
got = dict(re.findall(r"(\w+) \(\w+\) = ([0-9.e+-]+)", open(sys.argv[2]).read()))
n, cells, area, geom = int(got["n"]), int(got["cells"]), float(got["area"]), float(got["geom_area"])
print("extent: %d polygons, %d cells, %.0f m^2; --arrival: %d wet cells" % (n, cells, area, wet))
assert wet > 0 and cells == wet, (cells, wet)
assert abs(area - 8100.0 * wet) < 1e-6 * area and abs(geom - area) < 1e-6 * area, (area, geom)
PY
    python3 - "$TMP/extent_stats.json" "$TMP/sum.txt" <<'PY' || fail "--stats flood_extent is not the file's"
import json, re, sys
e = json.load(open(sys.argv[1]))["flood_extent"]
got = dict(re.findall(r"(\w+) \(\w+\) = ([0-9.e+-]+)", open(sys.argv[2]).read()))
assert e["polygons"] == int(got["n"]) and e["cells"] == int(got["cells"]), (e, got)
assert abs(e["area_m2"] - float(got["area"])) <= 1e-6 * e["area_m2"], (e, got)
print("--stats flood_extent:", e)
PY
    python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['type']=='FeatureCollection' and len(j['features'])>0" \
      "$TMP/extent.geojson" || fail "the GeoJSON holds no polygon"
    cp "$UTM" "$TMP/dem.tif"
    run_bad "extent.tif" "$UTM" --source 745834,4051181 --frames 1 --extent "$TMP/extent.tif"
    run_bad "--extent" "$TMP/dem.tif" --source 745834,4051181 --frames 1 --extent "$TMP/dem.tif"
    cmp -s "$UTM" "$TMP/dem.tif" || fail "the DEM was touched"
    run_bad "--extent" data/scenes/dam_break_box.json --frames 1 --extent "$TMP/box.gpkg"
    no_leftovers ;;
  *) echo "unknown case $CASE"; exit 1 ;;
esac
echo ok
