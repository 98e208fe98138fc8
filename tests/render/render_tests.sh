#!/usr/bin/env bash
# Render tests (CTest label "render"): real images from the viewer, off-screen through OSMesa
# and in a real X window under Xvfb. Each case is its own CTest test.
# usage: render_tests.sh CASE GISFLUID SOURCE_DIR BINARY_DIR
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"; BIN="$4"
TMP="$(mktemp -d)"
XPID=""; GPID=""
cleanup() {
  [ -n "$GPID" ] && kill "$GPID" 2>/dev/null
  [ -n "$XPID" ] && kill "$XPID" 2>/dev/null
  chmod -R u+w "$TMP" 2>/dev/null  # a case's read-only folder
  rm -rf "$TMP"
}
trap cleanup EXIT
cd "$SRC"
PNG="python3 $SRC/tests/render/pngstats.py"
DEM=data/volcano_maungawhau_10m.asc
fail() { echo "FAIL: $*"; exit 1; }
keep() {  # GISFLUID_RENDER_KEEP=DIR keeps the images of a case there (to look at them)
  [ -n "${GISFLUID_RENDER_KEEP:-}" ] || return 0
  mkdir -p "$GISFLUID_RENDER_KEEP"
  for f in "$@"; do cp "$TMP/$f" "$GISFLUID_RENDER_KEEP/$CASE-$f"; done
}
run() {  # run NAME ARGS...: gisfluid off-screen, stdout/stderr kept, exit status checked
  local name="$1"; shift
  timeout 50 "$EXE" "$@" >"$TMP/$name.out" 2>"$TMP/$name.err" </dev/null
  local rc=$?
  cat "$TMP/$name.out" "$TMP/$name.err" | sed "s/^/[$name] /"
  [ "$rc" -eq 0 ] || fail "$name: exit $rc"
}

start_xvfb() {  # a private Xvfb display, exported as DISPLAY
  command -v Xvfb >/dev/null && command -v xdotool >/dev/null && command -v import >/dev/null ||
    fail "Xvfb, xdotool or imagemagick missing (scripts/deps.sh installs them)"
  # Xvfb picks a free display itself and writes its number once it listens (-displayfd): no
  # race with another test starting one at the same moment (choosing a number here and starting
  # Xvfb on it could take one that another test's server answered on, and lose it when that
  # test ended).
  # -noreset: Xvfb resets when its last client leaves (the readiness check below is one), and a
  # window opened during the reset finds no server and runs headless
  Xvfb -displayfd 1 -noreset -screen 0 1280x720x24 -nolisten tcp >"$TMP/xvfb.display" 2>"$TMP/xvfb.log" &
  XPID=$!
  for _ in $(seq 200); do
    kill -0 "$XPID" 2>/dev/null || break
    n=$(tr -dc '0-9' <"$TMP/xvfb.display")
    if [ -n "$n" ] && DISPLAY=":$n" xdotool getdisplaygeometry >/dev/null 2>&1; then
      export DISPLAY=":$n"; return 0
    fi
    sleep 0.1
  done
  cat "$TMP/xvfb.log"; fail "no Xvfb display could be started"
}
start_window() {  # start_window LOG ARGS...: gisfluid in a window from $TMP (GPID), its id in $wid
  local log="$1"; shift
  (cd "$TMP" && exec timeout 100 "$EXE" "$@" --width 640 --height 400 >"$TMP/$log.out" 2>"$TMP/$log.err" </dev/null) &
  GPID=$!
  wait_window "$log"
}
wait_window() {  # wait_window [LOG]: the id of the gisfluid window of $GPID (LOG.err said on failure)
  wid=""
  for _ in $(seq 150); do
    wid=$(xdotool search --name gisfluid 2>/dev/null | head -1)
    [ -n "$wid" ] && break
    kill -0 "$GPID" 2>/dev/null || break
    sleep 0.2
  done
  [ -n "$wid" ] || { cat "$TMP/${1:-win}.err"; fail "no gisfluid window appeared"; }
}

check() {  # check WANT_IN_STDERR ARGS...: one frame of $DEM with ARGS is refused (exit 2) naming WANT
  local want="$1"; shift
  timeout 30 "$EXE" "$DEM" --headless --frames 1 "$@" >"$TMP/o" 2>"$TMP/e" </dev/null
  local rc=$?
  [ "$rc" -eq 2 ] || { cat "$TMP/e"; fail "$* : exit $rc, expected 2"; }
  grep -q -- "$want" "$TMP/e" || { cat "$TMP/e"; fail "$* : stderr does not name '$want'"; }
  echo "ok: $* -> exit 2: $(head -1 "$TMP/e")"
}
video_frames() {  # video_frames FILE.mp4: the frames ffprobe decodes
  ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames -of csv=p=0 "$1"
}
gpu_surface_like_cpu() {  # $TMP/gpu.{png,json} against $TMP/cpu.{png,json}: a GPU image's surface
  # drawn from its buffers (no particle read-back, nothing non-finite or below the terrain), its
  # triangle count within 3 % of the CPU's, the same depth ramp, its water-blue pixels within 10 %
  python3 - "$TMP/gpu.json" "$TMP/cpu.json" <<'PY' || fail "stats"
import json, sys
g, c = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert g["gpu"]["readbacks"] == 0 and g["below_terrain"] == 0 and g["nan_particles"] == 0, g
print("surface triangles: gpu %d cpu %d" % (g["surface_triangles"], c["surface_triangles"]))
assert c["surface_triangles"] > 1000, c["surface_triangles"]
assert abs(g["surface_triangles"] - c["surface_triangles"]) <= 0.03 * c["surface_triangles"]
# the depth colours' top grows with the water on both: from the GPU's one reduced word, from the
# CPU's mesh (the crater's block: 10.17 m deep columns on both, 0 .. 20 m; with no terrain, no
# depth: a particle diameter on both)
print("depth ramp top: gpu %g cpu %g" % (g["depth_ramp_top_m"], c["depth_ramp_top_m"]))
assert g["depth_ramp_top_m"] == c["depth_ramp_top_m"], (g["depth_ramp_top_m"], c["depth_ramp_top_m"])
PY
  local gw cw
  gw=$($PNG info "$TMP/gpu.png" | sed 's/.*water_pixels //'); cw=$($PNG info "$TMP/cpu.png" | sed 's/.*water_pixels //')
  echo "water pixels: gpu $gw cpu $cw"
  python3 -c "import sys; g, c = int(sys.argv[1]), int(sys.argv[2]); assert c > 2000 and abs(g - c) <= 0.10 * c, (g, c)" \
    "$gw" "$cw" || fail "the GPU surface does not show the CPU's water"
}

same_image() {  # same_image A B X0 Y0 X1 Y1 FRAC: in the box (X1, Y1 excluded) of PNGs A and B at most FRAC
  # of the pixels differ (by more than 30 summed over the channels), the water pixels within 1 %,
  # and A is a scene there (its luminance spread above 10), not one colour
  python3 - "$SRC/tests/render" "$@" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
from pngstats import read_png, is_water, lum
a, b = read_png(sys.argv[2]), read_png(sys.argv[3])
x0, y0, x1, y1 = map(int, sys.argv[4:8])
frac = float(sys.argv[8])
pa, pb = a[2], b[2]
box = [(x, y) for y in range(y0, y1) for x in range(x0, x1)]
differ = sum(1 for x, y in box if sum(abs(i - j) for i, j in zip(pa[y][x][:3], pb[y][x][:3])) > 30)
wa = sum(1 for x, y in box if is_water(pa[y][x][:3]))
wb = sum(1 for x, y in box if is_water(pb[y][x][:3]))
ls = [lum(pa[y][x]) for x, y in box]
m = sum(ls) / len(ls)
sd = (sum((v - m) ** 2 for v in ls) / len(ls)) ** 0.5
print("%s vs %s: %d of %d pixels differ; water pixels %d and %d; luminance spread %.1f"
      % (sys.argv[2].split("/")[-1], sys.argv[3].split("/")[-1], differ, len(box), wa, wb, sd))
assert sd > 10, "one colour: nothing drawn"
assert differ <= frac * len(box), differ
assert abs(wa - wb) <= 0.01 * max(wb, 1), (wa, wb)
PY
}

case "$CASE" in
  big_dem_window)
    # A DEM far over the cell budget opens in the window (issue 19): a 20000 x 20000 raster made
    # here with GDAL (a small ASCII grid of hills, resampled on the fly by a VRT: any GDAL raster
    # is a DEM), never committed. Its first frame comes within 30 s and the run stays under 3 GB;
    # the physics reads it at full resolution around the source; the terrain is paged tiles.
    start_xvfb
    awk 'BEGIN { n = 400; print "ncols " n; print "nrows " n; print "xllcorner 500000"; print "yllcorner 4100000";
                 print "cellsize 45";
                 for (r = 0; r < n; r++) { line = "";
                   for (c = 0; c < n; c++) line = line sprintf("%.2f ", 300 + 120 * sin(c / 23.0) * cos(r / 31.0) + 40 * sin((c + 2 * r) / 9.0) - 0.3 * r);
                   print line } }' > "$TMP/hills.asc"
    gdal_translate -q -a_srs EPSG:32616 "$TMP/hills.asc" "$TMP/hills.tif" || fail "gdal_translate"
    gdal_translate -q -of VRT -outsize 20000 20000 -r bilinear "$TMP/hills.tif" "$TMP/big.vrt" || fail "gdal_translate VRT"
    gdalinfo "$TMP/big.vrt" | grep -q "Size is 20000, 20000" || fail "the VRT is not 20000 x 20000"
    (exec timeout 110 "$EXE" "$TMP/big.vrt" --source 509000,4109000,50 --frames 20 --set fluid.particle_radius=0.5 --width 960 --height 540 \
      --stats "$TMP/big.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!; wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win.out" "$TMP/win.err" | sed 's/^/[big] /'
    [ "$rc" -eq 0 ] || fail "the viewer exited $rc"
    python3 - "$TMP/big.json" <<'PY' || fail "the big DEM's window"
import json, sys
s = json.load(open(sys.argv[1]))
r = s["terrain"]["read"]
print("first frame after %.1f s, peak memory %.0f MB, read %d x %d of %d x %d at %g pixels per node (around the sources: %s)"
      % (s["window_first_frame_s"], s["peak_memory_mb"], s["terrain"]["cols"], s["terrain"]["rows"],
         r["raster_cols"], r["raster_rows"], r["pixels_per_node"], r["around_sources"]))
assert s["window_first_frame_s"] <= 30.0, s["window_first_frame_s"]
assert s["peak_memory_mb"] <= 3072.0, s["peak_memory_mb"]
assert r["raster_cols"] == 20000 and r["full_resolution"] and r["around_sources"], r
assert s["particles"] > 0, s["particles"]
PY
    grep -q "reading the .* cells around the sources at full resolution" "$TMP/win.err" || fail "no note on what was read"
    ;;

  window_live)
    # The window stays live while the solver works (issue 19): with ~100k particles on the
    # Jacksboro DEM, where a frame of simulated time takes seconds here, the window's frame rate
    # stays within 2x of the same DEM with no water, the help key shows its overlay within a
    # second or two, and a click places a source while a step is in flight.
    start_xvfb
    J="$SRC/data/jacksboro_utm16n_90m.tif"
    (exec timeout 100 "$EXE" "$J" --no-source --frames 40 --width 960 --height 540 \
      --stats "$TMP/empty.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!; wait "$GPID"; GPID=""
    sed 's/^/[empty] /' "$TMP/win.out"
    cat > "$TMP/big.json" <<SCENE
{ "terrain": { "dem": "$J", "nodata": 0 },
  "fluid": { "method": "wcsph", "particle_radius": 1.5 },
  "blocks": [ { "min": [14000, 1100, 14000], "max": [14180, 1184, 14180] } ],
  "time": { "frame_dt": 0.25 } }
SCENE
    (exec timeout 150 "$EXE" "$TMP/big.json" --frames 100000 --width 960 --height 540 \
      --stats "$TMP/big_stats.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window
    sleep 8  # the solver is busy with the falling block now
    import -window "$wid" -depth 8 "PNG24:$TMP/nohelp.png" || fail "import failed"
    # the key, then a screenshot 0.5 s later (a screenshot itself takes ~0.6 s here, most of it
    # before the grab): the overlay must be there; one more try at 1 s under load
    xdotool key --window "$wid" h
    shown=""
    for wait_s in 0.5 0.5; do
      sleep "$wait_s"
      import -window "$wid" -depth 8 "PNG24:$TMP/help.png" || fail "import failed"
      d=$(compare -metric AE -extract 700x110+0+420 "$TMP/nohelp.png" "$TMP/help.png" null: 2>&1 | cut -d' ' -f1)
      if [ "${d%.*}" -gt 500 ] 2>/dev/null; then shown=1; break; fi
      echo "no help overlay yet ($d pixels differ)"
    done
    [ -n "$shown" ] || fail "the help key was not answered within a second"
    echo "help overlay shown ($d pixels of its box changed)"
    xdotool mousemove --window "$wid" 480 300 click 1
    for _ in $(seq 50); do grep -q '^source placed at ' "$TMP/win.out" && break; sleep 0.1; done
    grep -q '^source placed at ' "$TMP/win.out" || fail "the click was not answered during the step"
    sleep 4
    xdotool key --window "$wid" Escape
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win.out" "$TMP/win.err" | sed 's/^/[busy] /'
    [ "$rc" -eq 0 ] || fail "the viewer exited $rc"
    keep nohelp.png help.png
    # the frame rates (exit 3: only the busy window's rate under half the empty one's)
    rates() {
      python3 - "$1" "$2" <<'PY'
import json, sys
e = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
fe, fb = e["window_fps"], b["window_fps"]
print("window FPS: empty %.2f, busy %.2f (ratio %.2f); busy: %d particles, %d frames simulated, %d drawn, %.2f s simulated"
      % (fe, fb, fb / fe, b["particles"], b["frames"], b["window_frames_drawn"], b["sim_time_s"]))
assert b["particles"] > 90000, b["particles"]
# decoupled: the window drew many more frames than the solver finished
assert b["window_frames_drawn"] >= 2 * b["frames"], (b["window_frames_drawn"], b["frames"])
if fb < 0.5 * fe:
    print("the busy window drew at %.2f FPS, under half the empty one's %.2f" % (fb, fe))
    sys.exit(3)
PY
    }
    python3 -c "import json,sys; assert len(json.load(open(sys.argv[1]))['sources']) == 1" "$TMP/big_stats.json" ||
      fail "the click placed no source"
    rates "$TMP/empty.json" "$TMP/big_stats.json"; rc=$?
    if [ "$rc" -eq 3 ]; then
      # Both rates are wall-clock on 2 shared cores (ratios measured here from 0.34 to 0.66 in
      # one day, the same code): a second pair, measured the same way (the empty DEM, then the
      # busy block for 8 s), decides.
      echo "measuring the pair again"
      (exec timeout 100 "$EXE" "$J" --no-source --frames 40 --width 960 --height 540 \
        --stats "$TMP/empty2.json" >/dev/null 2>&1 </dev/null) &
      GPID=$!; wait "$GPID"; GPID=""
      (exec timeout 150 "$EXE" "$TMP/big.json" --frames 100000 --width 960 --height 540 \
        --stats "$TMP/big_stats2.json" >/dev/null 2>&1 </dev/null) &
      GPID=$!
      wait_window
      sleep 8
      xdotool key --window "$wid" Escape
      wait "$GPID"; GPID=""
      rates "$TMP/empty2.json" "$TMP/big_stats2.json"; rc=$?
    fi
    [ "$rc" -eq 0 ] || fail "frame rates"
    ;;

  window_interrupt)
    # Nothing lost in the window (issue 18): Ctrl-C (SIGINT) ends the run after the step and
    # writes every output for the time reached (exit 130); closing the window before --frames
    # does the same with exit 0 and "interrupted": true.
    start_xvfb
    for how in sigint close; do
      rm -f "$TMP/d.tif" "$TMP/s.json"
      (exec timeout 100 "$EXE" "$DEM" --source 295,325,100 --frames 100000 --width 640 --height 360 \
        --max-depth "$TMP/d.tif" --stats "$TMP/s.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
      GPID=$!
      wait_window
      sleep 3
      if [ "$how" = sigint ]; then pkill -INT -P "$GPID" -x gisfluid || kill -INT "$GPID"; want=130; by=SIGINT
      else xdotool key --window "$wid" Escape; want=0; by="window closed"; fi
      wait "$GPID"; rc=$?; GPID=""
      cat "$TMP/win.out" "$TMP/win.err" | sed "s/^/[$how] /"
      [ "$rc" -eq "$want" ] || fail "$how: exit $rc, expected $want"
      gdalinfo "$TMP/d.tif" >/dev/null 2>&1 || fail "$how: no max-depth raster"
      python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert s['interrupted'] and s['interrupted_by']==sys.argv[2] and s['sim_time_s']>0, s.get('interrupted_by')" \
        "$TMP/s.json" "$by" || fail "$how: the stats do not say interrupted by $by"
      ! ls "$TMP"/*.partial >/dev/null 2>&1 || fail "$how: a .partial was left"
    done ;;

  gpu_particles_screenshot)
    # --headless --gpu --screenshot: the particles drawn straight from the GPU solver's buffers
    # (GpuWater.h). A 700-particle dam break in its tank, 15 frames (0.3 s) on each device, the
    # same camera rule (focusOnWater; its radius is the 60 r floor in both): the GPU image has
    # the CPU's water within 10 % (measured 10233 vs 10513 px on llvmpipe), the water has moved
    # (its pixels' x extent 30 px or more wider than the GPU image at t = 0, which shows the
    # blocks as filled: 143 vs 83 px measured), and nothing came back from the GPU for the
    # frames or the image (gpu.readbacks 0).
    A=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320)
    run gpu "${A[@]}" --gpu --frames 15 --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run gpu0 "${A[@]}" --gpu --frames 0 --screenshot "$TMP/gpu0.png"
    run cpu "${A[@]}" --frames 15 --screenshot "$TMP/cpu.png"
    keep gpu.png gpu0.png cpu.png
    python3 - "$TMP/gpu.json" <<'PY' || fail "stats"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["fluid"]["device"] == "gpu", s["fluid"]
assert s["gpu"]["readbacks"] == 0, "particle read-backs: %s" % s["gpu"]["readbacks"]
assert s["particles"] == 700 and s["nan_particles"] == 0 and s["below_terrain"] == 0, s
PY
    # water pixels (pngstats' rule), and the sprites' blue (within 60 of 25,90,215) for the extent
    gw=$($PNG info "$TMP/gpu.png" | sed 's/.*water_pixels //'); cw=$($PNG info "$TMP/cpu.png" | sed 's/.*water_pixels //')
    g=$($PNG where "$TMP/gpu.png" 0 0 479 319 25 90 215 60); z=$($PNG where "$TMP/gpu0.png" 0 0 479 319 25 90 215 60)
    echo "water pixels: gpu $gw cpu $cw; sprite-blue (count mean_x mean_y min_x max_x): gpu $g | gpu at t = 0 $z"
    python3 - $gw $cw $g $z <<'PY' || fail "the GPU image does not show the CPU's water"
import sys
gw, cw = int(sys.argv[1]), int(sys.argv[2])
g, z = [list(map(float, sys.argv[3 + 5 * k:8 + 5 * k])) for k in range(2)]
assert cw > 2000, "the CPU image has little water: %d" % cw
assert abs(gw - cw) <= 0.10 * cw, "gpu %d vs cpu %d water pixels" % (gw, cw)
assert (g[4] - g[3]) >= (z[4] - z[3]) + 30, "the water did not move: x extent %d vs %d at t = 0" % (g[4] - g[3], z[4] - z[3])
PY
    ;;

  gpu_egl_screenshot)
    # --headless --gpu --screenshot and --record with the images drawn through EGL (a device's
    # compatibility-profile context, surfaceless, drawing into its own FBO; OffscreenContext.h)
    # and the passes in a core context on its share list (ComputeContext's ShareEgl):
    # GISFLUID_GPU_CONTEXT=egl forces both here (Mesa's EGL device, llvmpipe). The dam break of
    # gpu_particles_screenshot against the same run drawn through OSMesa (GISFLUID_GPU_CONTEXT=
    # osmesa): the stats say egl for both contexts, nothing came back from the GPU (gpu.readbacks
    # 0), the water pixels are within 10 % of OSMesa's (measured equal: 10513 and 10513) and at
    # most 1 % of the pixels below the Hud's text differ (measured 0; 10 % where EGL's device is
    # a GPU, another rasteriser); the 3 recorded frames likewise.
    B=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320)
    A=("${B[@]}" --frames 15)
    GISFLUID_GPU_CONTEXT=egl run egl "${A[@]}" --gpu --screenshot "$TMP/egl.png" --stats "$TMP/egl.json"
    GISFLUID_GPU_CONTEXT=osmesa run osmesa "${A[@]}" --gpu --screenshot "$TMP/osmesa.png" --stats "$TMP/osmesa.json"
    GISFLUID_GPU_CONTEXT=egl run eglrec "${A[@]}" --gpu --record-every 5 --record "$TMP/eglrec"
    GISFLUID_GPU_CONTEXT=osmesa run osmesarec "${A[@]}" --gpu --record-every 5 --record "$TMP/osmesarec"
    keep egl.png osmesa.png
    grep -q "images drawn through egl" "$TMP/egl.err" || fail "the run did not say it draws through egl"
    # EGL asked where it has no device (glvnd given no vendor): one message, exit 2; unasked, OSMesa
    __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json GISFLUID_GPU_CONTEXT=egl timeout 50 "$EXE" "${B[@]}" --frames 1 --gpu \
      --screenshot "$TMP/none.png" >"$TMP/none.out" 2>"$TMP/none.err" </dev/null
    rc=$?; cat "$TMP/none.err"
    [ "$rc" -eq 2 ] && grep -q "EGL drawing context (GISFLUID_GPU_CONTEXT=egl): EGL: no device" "$TMP/none.err" \
      || fail "no EGL device: exit $rc, not the refusal"
    __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json GISFLUID_GPU_CONTEXT=auto run noegl "${B[@]}" --frames 1 --gpu --screenshot "$TMP/noegl.png"
    grep -q "images drawn through osmesa" "$TMP/noegl.err" || fail "without EGL the images are not drawn through OSMesa"
    # not asked, with EGL's devices: the passes and the images on one driver, EGL for a hardware one
    GISFLUID_GPU_CONTEXT=auto run auto "${B[@]}" --frames 1 --gpu --screenshot "$TMP/auto.png" --stats "$TMP/auto.json"
    python3 - "$TMP/auto.json" <<'PY' || fail "auto: the drawing context is not the passes' kind"
import json, sys
g = json.load(open(sys.argv[1]))["gpu"]
print("auto run: gpu %s" % g)
software = any(k in g["renderer"] for k in ("llvmpipe", "softpipe", "swrast"))
assert g["draw_context"] == g["context"] == ("osmesa" if software else "egl"), g
assert g["draw_renderer"] == g["renderer"], g
PY
    python3 - "$TMP/egl.json" "$TMP/osmesa.json" <<'PY' || fail "stats"
import json, sys
e, o = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
print("egl run: gpu %s" % e["gpu"])
print("osmesa run: gpu %s" % o["gpu"])
assert e["fluid"]["device"] == "gpu" and e["gpu"]["context"] == "egl" and e["gpu"]["draw_context"] == "egl", e["gpu"]
assert e["gpu"]["renderer"] == e["gpu"]["draw_renderer"], e["gpu"]  # one display, one driver
assert o["gpu"]["context"] == "osmesa" and o["gpu"]["draw_context"] == "osmesa", o["gpu"]
assert e["gpu"]["readbacks"] == 0 and o["gpu"]["readbacks"] == 0, (e["gpu"], o["gpu"])
assert e["particles"] == 700 and e["nan_particles"] == 0 and e["below_terrain"] == 0, e
PY
    for pair in "egl.png osmesa.png" "eglrec/frame_000001.png osmesarec/frame_000001.png" \
                "eglrec/frame_000002.png osmesarec/frame_000002.png" "eglrec/frame_000003.png osmesarec/frame_000003.png"; do
      set -- $pair
      [ -s "$TMP/$1" ] && [ -s "$TMP/$2" ] || fail "no $1 or $2"
      python3 - "$SRC/tests/render" "$TMP/$1" "$TMP/$2" "$TMP/egl.json" "$TMP/osmesa.json" <<'PY' || fail "$1 does not show $2's water"
import json, sys
sys.path.insert(0, sys.argv[1])
# one rasteriser both ways (llvmpipe here): only the pixels' path differs, 1 %; EGL on a GPU: 10 %
same = json.load(open(sys.argv[4]))["gpu"]["draw_renderer"] == json.load(open(sys.argv[5]))["gpu"]["draw_renderer"]
from pngstats import read_png, water_count
a, b = read_png(sys.argv[2]), read_png(sys.argv[3])
w, h, pa = a
assert (w, h) == (b[0], b[1])
pb = b[2]
wa, wb = water_count(a), water_count(b)
rows = range(70, h - 30)  # below the Hud's text (its device line differs: egl vs osmesa)
differ = sum(1 for y in rows for x in range(w) if sum(abs(i - j) for i, j in zip(pa[y][x], pb[y][x])) > 30)
total = len(rows) * w
print("%s: water pixels egl %d osmesa %d; %d of %d pixels below the Hud differ" % (sys.argv[2].split("/")[-1], wa, wb, differ, total))
assert wb > 30 and abs(wa - wb) <= 0.10 * wb, (wa, wb)
assert differ <= (0.01 if same else 0.10) * total, differ
PY
    done
    ;;

  gpu_recording)
    # --headless --gpu --record / --video: each recorded frame drawn from the GPU solver's buffers
    # (the surface extracted there), no read-back. The dam break of gpu_particles_screenshot, 15
    # frames, every 5th recorded: 3 PNGs on each device from the same start view; the GPU's
    # frames hold the CPU's water within 15 % each, and the water has moved between the first and
    # the last (its sprite-blue x extent 2 px wider or more: the start view is wide); a video of
    # the same 3 frames decodes to 3 frames.
    A=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320 --frames 15 --record-every 5)
    run gpu "${A[@]}" --gpu --record "$TMP/gpu" --stats "$TMP/gpu.json"
    run cpu "${A[@]}" --record "$TMP/cpu"
    grep -q "recorded 3 frames to $TMP/gpu/" "$TMP/gpu.err" || fail "the GPU recording's path was not said"
    for k in 1 2 3; do
      [ -s "$TMP/gpu/frame_00000$k.png" ] || fail "no GPU frame $k"
      cp "$TMP/gpu/frame_00000$k.png" "$TMP/gpu$k.png"
    done
    [ ! -e "$TMP/gpu/frame_000004.png" ] || fail "more than 3 frames recorded"
    keep gpu1.png gpu3.png
    python3 - "$TMP/gpu.json" <<'PY' || fail "stats"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["fluid"]["device"] == "gpu" and s["gpu"]["readbacks"] == 0, s["gpu"]
assert s["particles"] == 700 and s["nan_particles"] == 0, s
PY
    for k in 1 2 3; do
      gw=$($PNG info "$TMP/gpu/frame_00000$k.png" | sed 's/.*water_pixels //')
      cw=$($PNG info "$TMP/cpu/frame_00000$k.png" | sed 's/.*water_pixels //')
      echo "frame $k water pixels: gpu $gw cpu $cw"
      python3 -c "import sys; g, c = int(sys.argv[1]), int(sys.argv[2]); assert c > 30 and abs(g - c) <= 0.15 * c, (g, c)" \
        "$gw" "$cw" || fail "GPU frame $k does not show the CPU's water"
    done
    g1=$($PNG where "$TMP/gpu/frame_000001.png" 0 0 479 319 25 90 215 60); g3=$($PNG where "$TMP/gpu/frame_000003.png" 0 0 479 319 25 90 215 60)
    echo "sprite-blue (count mean_x mean_y min_x max_x): frame 1 $g1 | frame 3 $g3"
    python3 - $g1 $g3 <<'PY' || fail "the water did not move between the recorded frames"
import sys
a, b = [list(map(float, sys.argv[1 + 5 * k:6 + 5 * k])) for k in range(2)]
assert (b[4] - b[3]) >= (a[4] - a[3]) + 2, "x extent %d then %d" % (a[4] - a[3], b[4] - b[3])
PY
    if command -v ffmpeg >/dev/null; then
      run vid "${A[@]}" --gpu --video "$TMP/gpu.mp4"
      n=$(video_frames "$TMP/gpu.mp4")
      echo "GPU video: $n frames"
      [ "$n" -eq 3 ] || fail "expected 3 frames in the GPU video, read $n"
    fi
    ;;

  gpu_surface_screenshot)
    # --headless --gpu --screenshot with render.surface mesh: the GPU's Marching Cubes
    # (GpuSurface) drawn from its triangle buffer with the water shading. The same dam break as
    # gpu_particles_screenshot; the CPU draws its isotropic surface of the same scene. The GPU
    # image's water within 10 % of the CPU's (measured 9957 vs 10249 px on llvmpipe), the
    # triangle counts (surface_triangles) within 3 % (measured equal, 5036), no particle
    # read-back (gpu.readbacks 0).
    A=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320 --frames 15 --set render.surface=mesh
       --set render.surface_kernel=isotropic)
    run gpu "${A[@]}" --gpu --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run cpu "${A[@]}" --screenshot "$TMP/cpu.png" --stats "$TMP/cpu.json"
    keep gpu.png cpu.png
    gpu_surface_like_cpu
    ;;

  gpu_aniso_thin_flow)
    # The gpu device draws the scene's render.surface_kernel, anisotropic by default as the
    # CPU's (GpuSurface with Yu & Turk's kernels): the flow of 500 particles down the Maungawhau
    # DEM after 10 s, spread a particle thick or thinner below the layer the source's disc is
    # filling (most of it scattered particles, drawn as the k_n blobs of kernels with under
    # N_eps neighbours), which the isotropic kernel never lifts to iso rho_0 / 2. Water pixels
    # are counted in the 281 px square about the image's centre that holds the flow, not the
    # depth legend's ramp (which shows with any water). The GPU's anisotropic water within 30 %
    # of the CPU's (measured 508 vs 525 px on llvmpipe), over 10 times its own isotropic
    # image's (measured 21 px: the disc's layer under way), no particle read-back. At iso
    # rho_0 / 2, the level where the two kernels part (a DEM's default 0.25 lifts the isotropic
    # blobs too: 404 px against 1218).
    A=(data/volcano_maungawhau_10m.asc --headless --source 378,307 --frames 300 --width 640 --height 360
       --set render.iso=0.5)
    run gpu "${A[@]}" --gpu --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run gpu_iso "${A[@]}" --gpu --set render.surface_kernel=isotropic --screenshot "$TMP/gpu_iso.png"
    run cpu "${A[@]}" --screenshot "$TMP/cpu.png"
    keep gpu.png gpu_iso.png cpu.png
    python3 - "$TMP/gpu.json" <<'PY' || fail "stats"
import json, sys
g = json.load(open(sys.argv[1]))
assert g["gpu"]["readbacks"] == 0 and g["below_terrain"] == 0 and g["nan_particles"] == 0, g
assert g["surface_triangles"] > 1000, g["surface_triangles"]
PY
    flow() { $PNG water "$1" 320 190 140 | sed 's/water pixels: \([0-9]*\).*/\1/'; }
    gw=$(flow "$TMP/gpu.png")
    giw=$(flow "$TMP/gpu_iso.png")
    cw=$(flow "$TMP/cpu.png")
    echo "water pixels about the centre: gpu anisotropic $gw, cpu anisotropic $cw, gpu isotropic $giw"
    [ "$cw" -gt 300 ] || fail "the CPU's thin flow shows $cw water pixels"
    [ $((10 * gw)) -ge $((7 * cw)) ] && [ $((10 * gw)) -le $((13 * cw)) ] || fail "gpu $gw water pixels, cpu $cw"
    [ $((10 * giw)) -lt "$gw" ] || fail "the isotropic image ($giw px) is like the anisotropic one ($gw)"
    ;;

  gpu_speed_colours)
    # render.water_colour speed on the GPU surface (GpuSurface's 8th float: the mean speed of the
    # particles in the vertex's column, from the solver's velocity buffers, FluidNode's rule):
    # the dam break of gpu_surface_screenshot at t = 0.3 s coloured by speed on both devices,
    # and by depth on the GPU (no terrain: the view angle's colours only). The speed ramp (light
    # slow, dark fast, 0 .. 2 m/s here) lightens the water: the GPU's mean water colour within 6
    # per channel of the CPU's (measured 52.5 115.7 169.6 vs 52.8 115.8 169.6 on llvmpipe), over
    # 30 above the depth image's in green (measured 115.7 vs 65.8); no particle read-back.
    A=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320 --frames 15 --set render.surface=mesh
       --set render.surface_kernel=isotropic)
    run gpu "${A[@]}" --gpu --set render.water_colour=speed --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run depth "${A[@]}" --gpu --screenshot "$TMP/depth.png"
    run cpu "${A[@]}" --set render.water_colour=speed --screenshot "$TMP/cpu.png" --stats "$TMP/cpu.json"
    keep gpu.png depth.png cpu.png
    gpu_surface_like_cpu
    python3 - "$SRC/tests/render" "$TMP" <<'PY' || fail "speed colours"
import sys
sys.path.insert(0, sys.argv[1])
import pngstats as P
def mean_water(name):
    w, h, px = P.read_png("%s/%s.png" % (sys.argv[2], name))
    water = [p for row in px for p in row if P.is_water(p)]
    assert len(water) > 2000, (name, len(water))
    return [sum(p[i] for p in water) / len(water) for i in range(3)]
g, c, d = mean_water("gpu"), mean_water("cpu"), mean_water("depth")
print("mean water colour: gpu speed %.1f %.1f %.1f, cpu speed %.1f %.1f %.1f, gpu depth %.1f %.1f %.1f" % tuple(g + c + d))
assert all(abs(g[i] - c[i]) <= 6 for i in range(3)), "the GPU's speed colours are not the CPU's"
assert g[1] > d[1] + 30, "the speed colours look like the depth ones"
PY
    ;;

  gpu_terrain_surface_screenshot)
    # The GPU surface on a DEM, with the depth colours (GpuSurface's 7th float: the height above
    # the terrain capped by the columns' water, FluidNode's rule) and the water legend: a block
    # of 1125 particles dropped into Maunga Whau's crater, 1 s, on both devices. The water-blue
    # pixels within 10 % (measured 6046 vs 6095 on llvmpipe; coloured by the view angle only,
    # the GPU's water read 3185), the triangle counts within 3 % (measured equal), no read-back.
    printf '{"terrain": {"dem": "%s/data/volcano_maungawhau_10m.asc", "bed_friction": "none"},
      "fluid": {"method": "wcsph", "particle_radius": 1.0},
      "blocks": [{"min": [280, 175, 310], "max": [310, 185, 340]}],
      "time": {"frame_dt": 0.1, "frames": 10},
      "render": {"surface": "mesh", "surface_kernel": "isotropic"}}' "$SRC" > "$TMP/crater.json"
    run gpu "$TMP/crater.json" --headless --gpu --width 640 --height 400 --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run cpu "$TMP/crater.json" --headless --width 640 --height 400 --screenshot "$TMP/cpu.png" --stats "$TMP/cpu.json"
    keep gpu.png cpu.png
    gpu_surface_like_cpu
    ;;

  gpu_source_framed)
    # A source on the bundled Jacksboro DEM, no blocks, the automatic view: the GPU image's
    # camera aims at the water, as the CPU's does, from a strided sample of its positions
    # (gpu.position_samples), not the particles (gpu.readbacks 0). Measured: 4787 water pixels
    # against the CPU's 5470; aimed at the source's start view instead, 2882 (and after 240
    # frames the view was the whole 40 km DEM, the stream a speck).
    A=(data/scenes/jacksboro_utm.json --headless --frames 120 --width 640 --height 400 --set fluid.method=wcsph)
    run gpu "${A[@]}" --gpu --screenshot "$TMP/gpu.png" --stats "$TMP/gpu.json"
    run cpu "${A[@]}" --screenshot "$TMP/cpu.png" --stats "$TMP/cpu.json"
    keep gpu.png cpu.png
    python3 - "$TMP/gpu.json" <<'PY' || fail "stats"
import json, sys
g = json.load(open(sys.argv[1]))
assert g["gpu"]["readbacks"] == 0 and g["gpu"]["position_samples"] == g["particles"] > 100, g["gpu"]
PY
    gw=$($PNG info "$TMP/gpu.png" | sed 's/.*water_pixels //'); cw=$($PNG info "$TMP/cpu.png" | sed 's/.*water_pixels //')
    echo "water pixels: gpu $gw cpu $cw"
    python3 -c "import sys; g, c = int(sys.argv[1]), int(sys.argv[2]); assert c > 1000 and g > 0.7 * c, (g, c)" \
      "$gw" "$cw" || fail "the GPU image is not aimed at the water" ;;

  not_blank)
    # A bundled projected DEM, the whole of it in view: terrain colours vary across the image.
    run shot data/jacksboro_utm16n_90m.tif --headless --frames 0 --view dem --screenshot "$TMP/dem.png"
    [ -s "$TMP/dem.png" ] || fail "no screenshot written"
    [ ! -e "$TMP/dem.png.partial" ] || fail "a partial file was left"
    keep dem.png
    $PNG info "$TMP/dem.png"
    $PNG not_blank "$TMP/dem.png" || fail "blank image" ;;

  hud_map_aids)
    # The Hud's map aids in an off-screen 1280 x 720 image of the whole DEM seen from the south:
    # the legend's ramp (terrain.frag's colours, pale at the top, green at the bottom) at
    # x 1240..1256, y 150..330; the north arrow's red half above its centre (1236, 100): north is up;
    # the scale bar's white and black segments on row 680, ending 24 px off the right edge.
    run shot data/jacksboro_utm16n_90m.tif --headless --frames 0 --view dem --screenshot "$TMP/hud.png"
    keep hud.png
    read -r tr tg tb < <($PNG mean "$TMP/hud.png" 1248 154 2)
    read -r mr mg mb < <($PNG mean "$TMP/hud.png" 1248 240 2)
    read -r br bg bb < <($PNG mean "$TMP/hud.png" 1248 326 2)
    read -r rn _ ry _ _ < <($PNG where "$TMP/hud.png" 1190 50 1270 150 219 31 20 40)
    read -r wn _ _ wx0 wx1 < <($PNG where "$TMP/hud.png" 600 680 1279 680 255 255 255 10)
    read -r kn _ _ kx0 kx1 < <($PNG where "$TMP/hud.png" 600 680 1279 680 0 0 0 10)
    echo "legend top $tr $tg $tb, middle $mr $mg $mb, bottom $br $bg $bb; arrow red $rn px at mean y $ry;" \
         "scale bar row: white $wn px from x $wx0, black $kn px to x $kx1"
    python3 - "$tr" "$tg" "$tb" "$mr" "$mg" "$mb" "$br" "$bg" "$bb" "$rn" "$ry" "$wn" "$wx0" "$kn" "$kx1" <<'PY' || fail "map aids"
import sys
tr, tg, tb, mr, mg, mb, br, bg, bb, rn, ry, wn, wx0, kn, kx1 = map(float, sys.argv[1:])
near = lambda a, b: all(abs(x - y) <= 15 for x, y in zip(a, b))
assert near((tr, tg, tb), (230, 225, 216)), "legend top is not the ramp's pale summit"
assert near((mr, mg, mb), (204, 189, 107)), "legend middle is not the ramp's ochre"
assert near((br, bg, bb), (46, 105, 47)), "legend bottom is not the ramp's green lowland"
assert rn >= 30 and ry < 100 - 5, "no red north arrow pointing up"
assert wn >= 60 and kn >= 60, "no white and black scale bar"
assert abs(kx1 - 1256) <= 2, "the scale bar does not end 24 px off the right edge"
span = kx1 - wx0 + 1
assert 0.126 * 1280 - 3 <= span <= 0.317 * 1280 + 3, "the scale bar spans %d px" % span
print("map aids ok: scale bar %d px" % span)
PY
    ;;

  record_frames)
    # --record writes every frame (or every N-th) as numbered PNGs, the folder created.
    run rec "$DEM" --headless --frames 6 --set time.frame_dt=0.1 --width 320 --height 200 --record "$TMP/rec"
    n=$(ls "$TMP/rec" | grep -c '^frame_[0-9]\{6\}\.png$')
    [ "$n" -eq 6 ] || { ls "$TMP/rec"; fail "expected 6 frames, got $n"; }
    [ "$(ls "$TMP/rec" | wc -l)" -eq 6 ] || fail "other files in the folder"
    for f in "$TMP"/rec/frame_00000{1..6}.png; do $PNG info "$f" >/dev/null || fail "$f is not a PNG"; done
    grep -q "recorded 6 frames to $TMP/rec/" "$TMP/rec.err" || fail "the recording's path was not said"
    run rec2 "$DEM" --headless --frames 7 --set time.frame_dt=0.1 --width 320 --height 200 --record "$TMP/rec2" --record-every 2
    n=$(ls "$TMP/rec2" | grep -c '^frame_[0-9]\{6\}\.png$')
    [ "$n" -eq 3 ] || fail "--record-every 2 of 7 frames: expected 3, got $n"
    echo "frames: 6 of 6, 3 of 7 every 2" ;;

  tank_view)
    # A scene with no terrain starts with its tank in the frame (ViewerApp::fitBoxInView), drawn
    # as a floor and twelve edges: the first recorded frame of the dam break shows its water
    # large (measured 5258 water pixels of 64000; 70 when the view fitted the world's bound, the
    # water a speck) and the floor beside it (9.5 % of the image).
    rm -rf "$TMP/tank"
    run tank "$SRC/data/scenes/dam_break_box.json" --headless --frames 1 --width 320 --height 200 --record "$TMP/tank"
    w=$($PNG info "$TMP/tank/frame_000001.png" | sed 's/.*water_pixels //')
    floor=$($PNG share "$TMP/tank/frame_000001.png" 158 158 153 6)
    echo "tank view: $w water pixels of 64000, floor share $floor"
    [ "$w" -ge 3200 ] || fail "the water covers $w pixels of 64000: the tank is not framed"
    python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= 0.02 else 1)" "$floor" || fail "no tank floor ($floor)"
    cp "$TMP/tank/frame_000001.png" "$TMP/tank.png"; keep tank.png ;;

  record_bad_folder)
    check "not a folder" --record "$DEM"
    check "holds the input" --record data
    check "holds the input" --record "$SRC/data/"
    check "cannot be created" --record /no/such/folder/frames
    touch "$TMP/shot.png"; mkdir -p "$TMP/f"
    check "one of its frames" --record "$TMP/f" --screenshot "$TMP/f/frame_000001.png"
    [ -z "$(ls "$TMP/f")" ] || fail "a refused run wrote frames" ;;

  video_mp4)
    command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null || fail "ffmpeg missing (scripts/deps.sh installs it)"
    run vid "$DEM" --headless --frames 12 --set time.frame_dt=0.1 --width 320 --height 240 --video "$TMP/v.mp4"
    [ -s "$TMP/v.mp4" ] || fail "no video"
    [ ! -e "$TMP/v.mp4.partial" ] || fail "a partial video was left"
    n=$(video_frames "$TMP/v.mp4")
    codec=$(ffprobe -v error -select_streams v:0 -show_entries stream=codec_name -of csv=p=0 "$TMP/v.mp4")
    echo "video: $n frames, $codec"
    [ "$n" -eq 12 ] || fail "expected 12 frames in the video, read $n"
    # an odd size is padded to an even one (yuv420p)
    run odd "$DEM" --headless --frames 3 --width 321 --height 201 --video "$TMP/odd.mp4"
    n=$(video_frames "$TMP/odd.mp4")
    [ "$n" -eq 3 ] || fail "odd size: expected 3 frames, read $n" ;;

  video_interrupt)
    # Ctrl-C keeps what was recorded: the run ends after the frame, the video is closed and
    # renamed (as many frames as PNGs), nothing partial is left, exit 130.
    command -v ffprobe >/dev/null || fail "ffmpeg missing (scripts/deps.sh installs it)"
    "$EXE" "$DEM" --headless --frames 100000 --set time.frame_dt=0.1 --width 320 --height 240 \
      --record "$TMP/rec" --video "$TMP/v.mp4" >"$TMP/o" 2>"$TMP/e" </dev/null &
    GPID=$!
    for _ in $(seq 300); do [ -e "$TMP/rec/frame_000005.png" ] && break; sleep 0.1; done
    [ -e "$TMP/rec/frame_000005.png" ] || { cat "$TMP/e"; fail "no frames recorded within 30 s"; }
    kill -INT "$GPID"
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/e"
    [ "$rc" -eq 130 ] || fail "expected exit 130, got $rc"
    [ ! -e "$TMP/v.mp4.partial" ] || fail "a partial video was left"
    n=$(ls "$TMP/rec" | grep -c '^frame_[0-9]\{6\}\.png$')
    v=$(video_frames "$TMP/v.mp4")
    echo "interrupted: $n PNGs, $v video frames"
    [ "$n" -ge 5 ] && [ "$v" -eq "$n" ] || fail "the video holds $v frames of the $n recorded" ;;

  video_bad_paths)
    check "/no/such/folder/v.mp4" --video /no/such/folder/v.mp4
    check ".mp4" --video "$TMP/v.avi"
    check "$TMP" --video "$TMP"
    mkdir "$TMP/d.mp4"; check "d.mp4" --video "$TMP/d.mp4"
    check "--video" --video ""
    # no ffmpeg on PATH: exit 2 naming it, before anything runs
    timeout 30 env PATH=/nonexistent-bin "$EXE" "$DEM" --headless --frames 1 --video "$TMP/v.mp4" >"$TMP/o" 2>"$TMP/e" </dev/null
    rc=$?
    [ "$rc" -eq 2 ] || { cat "$TMP/e"; fail "no ffmpeg: exit $rc, expected 2"; }
    grep -q ffmpeg "$TMP/e" || { cat "$TMP/e"; fail "no ffmpeg: the message does not name ffmpeg"; }
    [ ! -e "$TMP/v.mp4" ] && [ ! -e "$TMP/v.mp4.partial" ] || fail "no ffmpeg: a video file was left"
    echo "ok: no ffmpeg -> exit 2: $(head -1 "$TMP/e")" ;;

  window_save)
    # Key o writes the GIS outputs now: with none named, max depth, arrival and the flooded
    # extent next to the scene, named after it (the HUD and stderr say where); with --max-depth,
    # that file, before the run ends.
    start_xvfb
    printf '{"terrain":{"dem":"%s"}}' "$SRC/$DEM" > "$TMP/pool.json"
    start_window win "$TMP/pool.json" --frames 3000
    sleep 3
    xdotool key --window "$wid" o; sleep 2
    [ -s "$TMP/pool_max_depth.tif" ] && [ -s "$TMP/pool_arrival.tif" ] && [ -s "$TMP/pool_extent.gpkg" ] ||
      { cat "$TMP/win.err"; fail "key o wrote no outputs next to the scene"; }
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.err"
    grep -q "saved $TMP/pool_max_depth.tif, $TMP/pool_arrival.tif, $TMP/pool_extent.gpkg" "$TMP/win.err" ||
      fail "where they went was not said"
    ogrinfo -ro -so "$TMP/pool_extent.gpkg" flood_extent | grep -q "Feature Count: [1-9]" || fail "the saved extent holds no polygon"
    max=$(gdalinfo -stats "$TMP/pool_max_depth.tif" 2>/dev/null | sed -n 's/.*STATISTICS_MAXIMUM=//p' | head -1)
    python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 0 else 1)" "${max:-0}" || fail "the saved max depth is dry ($max)"
    start_window win2 "$TMP/pool.json" --frames 3000 --max-depth "$TMP/named.tif"
    sleep 3
    xdotool key --window "$wid" o; sleep 2
    [ -s "$TMP/named.tif" ] || { cat "$TMP/win2.err"; fail "key o did not write --max-depth"; }
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    grep -q "saved $TMP/named.tif" "$TMP/win2.err" || fail "the named raster was not said"
    [ -e "$TMP/pool_max_depth.tif.partial" ] && fail "a partial file was left"
    echo "window save: max depth $max m" ;;

  window_click_discharge)
    # Keys , and . halve and double the discharge the next click gives a source (the HUD's
    # cursor line and stderr say it; the stdout line of each placement names it), within
    # [1e-3, 1e7] m^3/s; the sources already placed keep theirs. And the help overlay lies on a
    # dark panel: the strip right of its last line is darker with it than without it.
    start_xvfb
    start_window win "$SRC/$DEM" --no-source --frames 100000 --stats "$TMP/stats.json"
    sleep 3
    import -window "$wid" -depth 8 "PNG24:$TMP/nohelp.png" || fail "import failed"
    xdotool key --window "$wid" h; sleep 1.5
    import -window "$wid" -depth 8 "PNG24:$TMP/help.png" || fail "import failed"
    xdotool key --window "$wid" h
    keep nohelp.png help.png
    before=$(convert "$TMP/nohelp.png" -crop 300x10+320+356 -colorspace gray -format '%[fx:mean]' info:)
    after=$(convert "$TMP/help.png" -crop 300x10+320+356 -colorspace gray -format '%[fx:mean]' info:)
    echo "help panel strip: mean grey $before without the overlay, $after with it"
    python3 -c "import sys; b, a = map(float, sys.argv[1:]); sys.exit(0 if a < 0.75 * b else 1)" "$before" "$after" ||
      fail "the help overlay has no dark panel behind it ($before -> $after)"
    xdotool key --window "$wid" period period; sleep 0.3
    xdotool mousemove --window "$wid" 320 200 click 1; sleep 0.5
    xdotool key --window "$wid" comma comma comma; sleep 0.3
    xdotool mousemove --window "$wid" 300 230 click 1; sleep 0.5
    for _ in $(seq 40); do xdotool key --window "$wid" period; done; sleep 0.5
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.out"; grep 'click discharge' "$TMP/win.err" | head -3
    grep -q 'click discharge 1e+07 m^3/s (its limit)' "$TMP/win.err" || fail "the upper bound was not kept or not said"
    python3 - "$TMP/stats.json" "$TMP/win.out" <<'PY' || fail "the clicked sources' discharges"
import json, re, sys
s = json.load(open(sys.argv[1]))
q0 = 50 * (2 * s["particle_radius_m"]) ** 3  # the scene's default: 50 particle volumes a second
got = [src["discharge_m3_s"] for src in s["sources"]]
assert len(got) == 2, got
assert abs(got[0] - 4 * q0) < 1e-6 * q0 and abs(got[1] - 0.5 * q0) < 1e-6 * q0, (got, q0)
said = [float(m) for m in re.findall(r"^source placed at \S+ \S+ \S+ \((\S+) m\^3/s\)$", open(sys.argv[2]).read(), re.M)]
assert said == [4 * q0, 0.5 * q0], said
assert all(src["emitted_particles"] > 0 for src in s["sources"]), s["sources"]
print("click discharges", got, "of the default", q0)
PY
    ;;

  window_save_readonly)
    # Key o with no output named and a scene whose folder cannot be written (a read-only share):
    # max depth, arrival and extent go to the working folder instead, and the message says why;
    # nothing is written beside the scene. Root writes anywhere, so as root the window runs as
    # user nobody (setpriv), from copies of the program and its shaders it can read.
    start_xvfb
    chmod 711 "$TMP"
    mkdir -p "$TMP/share" "$TMP/work"
    cp "$SRC/$DEM" "$TMP/share/dem.asc"
    printf '{"terrain":{"dem":"dem.asc"}}' > "$TMP/share/flood.json"
    chmod 555 "$TMP/share"; chmod 777 "$TMP/work"
    as=()
    RUN_EXE="$EXE"
    if [ "$(id -u)" -eq 0 ]; then
      command -v setpriv >/dev/null || fail "setpriv missing (util-linux)"
      mkdir -m 755 "$TMP/prog"; cp "$EXE" "$TMP/prog/gisfluid"; cp -r "$SRC/shaders" "$TMP/prog/shaders"
      chmod -R a+rX "$TMP/prog"
      RUN_EXE="$TMP/prog/gisfluid"
      export GISFLUID_SHADER_DIR="$TMP/prog/shaders"
      as=(setpriv --reuid=65534 --regid=65534 --clear-groups)
    fi
    (cd "$TMP/work" && exec timeout 100 "${as[@]}" "$RUN_EXE" "$TMP/share/flood.json" --frames 3000 --width 640 --height 400 \
      >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window win
    sleep 3
    xdotool key --window "$wid" o; sleep 2
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.err"
    for f in flood_max_depth.tif flood_arrival.tif flood_extent.gpkg; do
      [ -s "$TMP/work/$f" ] || fail "key o did not write $f into the working folder"
      [ ! -e "$TMP/share/$f" ] || fail "$f was written beside the scene"
    done
    grep -q "saved $TMP/work/flood_max_depth.tif, $TMP/work/flood_arrival.tif, $TMP/work/flood_extent.gpkg (t = [0-9.]* s); the scene's folder $TMP/share is not writable" "$TMP/win.err" ||
      fail "the message does not say where they went and why"
    ls "$TMP/work" | grep -q partial && fail "a partial file was left"
    echo "window save, read-only scene folder: written to the working folder" ;;

  window_footprint)
    # Key w in the window: the footprint shows from then on (the HUD and stderr say so), and w
    # again hides it. Screenshots (key c) with it and without, a second apart: many more
    # water-coloured pixels about the flow with it (measured 315 vs 79, under load 2.4 with a
    # build beside it; the window shows the whole DEM, the flow a few cells of it). At iso
    # rho_0 / 2: the water itself is thinner there than at a DEM's default 0.25, which drew 301
    # pixels without the footprint, 640 with it.
    start_xvfb
    start_window win "$SRC/$DEM" --source 378,307,300 --frames 3000 --set render.iso=0.5
    sleep 1.5
    xdotool key --window "$wid" w; sleep 5
    xdotool key --window "$wid" c; sleep 0.7
    xdotool key --window "$wid" w; sleep 0.5
    xdotool key --window "$wid" c; sleep 0.7
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.err"
    grep -q "footprint: where the water goes from now on" "$TMP/win.err" || fail "key w did not say the footprint"
    [ -s "$TMP/gisfluid-screenshot-001.png" ] && [ -s "$TMP/gisfluid-screenshot-002.png" ] || fail "no screenshots"
    keep gisfluid-screenshot-001.png gisfluid-screenshot-002.png
    with=$($PNG water "$TMP/gisfluid-screenshot-001.png" 320 200 150 | sed 's/water pixels: \([0-9]*\).*/\1/')
    without=$($PNG water "$TMP/gisfluid-screenshot-002.png" 320 200 150 | sed 's/water pixels: \([0-9]*\).*/\1/')
    echo "window footprint: $with water pixels about the flow with it, $without without"
    [ "$with" -ge 60 ] && [ "$with" -ge $((3 * without)) ] || fail "the footprint did not show ($with vs $without)"
    ;;

  window_record_pace)
    # --record in the cpu window keeps at most 30 drawn frames a wall second (the rate its video
    # plays at), and nearly every one while the window draws fewer: an empty 320 x 200 window
    # (the fastest it draws) for 90 frames of 1/30 s, which the window's pace plays in ~3 s.
    start_xvfb
    (exec timeout 60 "$EXE" "$SRC/$DEM" --no-source --width 320 --height 200 --frames 90 --record "$TMP/rec" \
      --stats "$TMP/pace.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!; wait "$GPID"; rc=$?; GPID=""
    [ "$rc" -eq 0 ] || { cat "$TMP/win.err"; fail "the viewer exited $rc"; }
    n=$(ls "$TMP/rec" | grep -c '^frame_[0-9]\{6\}\.png$')
    python3 - "$TMP/pace.json" "$n" <<'PY' || fail "the recording's pace"
import json, sys
s = json.load(open(sys.argv[1])); n = int(sys.argv[2])
drawn, fps = s["window_frames_drawn"], s["window_fps"]
wall = drawn / fps
print("drawn %d frames at %.1f FPS in %.2f s, recorded %d (at most %.0f at 30 a second)" % (drawn, fps, wall, n, 30 * wall))
assert n <= 30 * wall + 2, "more than 30 recorded frames a wall second"
assert n >= 0.8 * min(drawn, 30 * wall) - 2, "frames left out while the window drew under 30 a second"
PY
    ;;

  window_record)
    # In the window, key v starts recording into ./gisfluid-record-001/ and says its full path;
    # v again stops it. Key c says the screenshot's full path.
    start_xvfb
    start_window win "$SRC/$DEM" --frames 3000
    sleep 1.5
    xdotool key --window "$wid" v; sleep 2
    xdotool key --window "$wid" v; sleep 0.5
    xdotool key --window "$wid" c; sleep 1
    # v twice at once: within one drawn frame nothing is recorded, and no empty folder is left
    xdotool key --delay 0 --window "$wid" v v; sleep 0.5
    xdotool key --window "$wid" bracketright; sleep 0.3
    xdotool key --window "$wid" bracketleft; xdotool key --window "$wid" bracketleft; sleep 0.3
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.err"
    # ] doubles the target rate, [ halves it: the three targets said are r, r/2, r/4
    python3 - "$TMP/win.err" <<'PY' || fail "keys [ and ] did not set the target rate"
import re, sys
r = [float(x) for x in re.findall(r"target ([0-9.e+-]+) simulated s per wall s", open(sys.argv[1]).read())]
assert len(r) == 3 and abs(r[1] / r[0] - 0.5) < 0.01 and abs(r[2] / r[0] - 0.25) < 0.01, r
print("targets", r)
PY
    grep -q "recording to $TMP/gisfluid-record-001/" "$TMP/win.err" || fail "the recording's path was not said"
    grep -q "recorded [0-9]* frames to $TMP/gisfluid-record-001/" "$TMP/win.err" || fail "the recording did not stop"
    n=$(ls "$TMP/gisfluid-record-001" | grep -c '^frame_[0-9]\{6\}\.png$')
    [ "$n" -ge 5 ] || fail "only $n frames recorded in 2 s"
    grep -q "recorded $n frames" "$TMP/win.err" || fail "the frames said are not the frames written ($n)"
    if grep -q "recorded no frame; $TMP/gisfluid-record-002 is removed" "$TMP/win.err"; then
      [ ! -e "$TMP/gisfluid-record-002" ] || fail "the empty recording's folder was left"
      echo "v v: no frame recorded, its folder removed"
    else
      m=$(ls "$TMP/gisfluid-record-002" | grep -c '^frame_[0-9]\{6\}\.png$')
      [ "$m" -ge 1 ] || fail "an empty recording folder was left"
      grep -q "recorded $m frames to $TMP/gisfluid-record-002/" "$TMP/win.err" || fail "the second recording's frames were not said"
      echo "v v: the two keys fell in two drawn frames ($m recorded)"
    fi
    grep -q "screenshot $TMP/gisfluid-screenshot-001.png" "$TMP/win.err" || fail "the screenshot's full path was not said"
    [ -s "$TMP/gisfluid-screenshot-001.png" ] || fail "no screenshot"
    echo "window recording: $n frames" ;;

  source_differs)
    # The same run (same camera: --view dem) with and without a source. The source goes where
    # pixel (PX,PY) looks at: a first run with --click there reports that terrain point.
    PX=505; PY=335
    run probe "$DEM" --headless --no-source --frames 0 --view dem --click "$PX,$PY"
    read -r X Y _ < <(sed -n 's/^source placed at //p' "$TMP/probe.out")
    [ -n "${X:-}" ] || fail "the probe click placed no source"
    run with "$DEM" --headless --no-source --source "$X,$Y,60" --frames 100 --set time.frame_dt=0.1 --view dem --screenshot "$TMP/with.png"
    run without "$DEM" --headless --no-source --frames 100 --set time.frame_dt=0.1 --view dem --screenshot "$TMP/without.png"
    $PNG info "$TMP/with.png"
    keep with.png without.png
    $PNG differ "$TMP/with.png" "$TMP/without.png" "$PX" "$PY" 60 || fail "no water drawn around the source" ;;

  gauge_flags)
    # --gauge puts a yellow flag at each gauge on the terrain and the HUD reads each one's last
    # depth; the same run without gauges has none of the flag's yellow (measured 344 pixels
    # within 40 of it with two gauges on the bundled Jacksboro flood, 0 without).
    S=data/scenes/jacksboro_utm.json
    run with "$S" --headless --gauge 745834,4051181,release --gauge 745564.219,4050551.162,valley \
        --gauge-series "$TMP/g.csv" --screenshot "$TMP/with.png"
    run without "$S" --headless --screenshot "$TMP/without.png"
    keep with.png without.png
    read -r nw _ < <($PNG where "$TMP/with.png" 0 0 1279 719 255 209 20 40)
    read -r n0 _ < <($PNG where "$TMP/without.png" 0 0 1279 719 255 209 20 40)
    echo "flag-yellow pixels: $nw with the gauges, $n0 without"
    [ "$nw" -ge $((n0 + 100)) ] || fail "no gauge flags drawn ($nw vs $n0)"
    # the HUD's line of readings (under the cursor's line, rows 68..84): text there with the
    # gauges, the bare view without them
    python3 - "$SRC/tests/render" "$TMP/with.png" "$TMP/without.png" <<'PY' || fail "no gauge readings under the HUD's stats"
import sys
sys.path.insert(0, sys.argv[1])
from pngstats import read_png
(w, h, a), (_, _, b) = read_png(sys.argv[2]), read_png(sys.argv[3])
differ = sum(1 for y in range(68, 85) for x in range(0, 400) if sum(abs(int(u) - int(v)) for u, v in zip(a[y][x], b[y][x])) > 120)
print("HUD pixels changed by the gauges' line:", differ)
assert differ > 150, differ
PY
    ;;

  view_sources)
    # --view sources frames the water's own scale (a dozen inlet radii), not a fraction of the
    # DEM: on the 30 km WGS84 Jacksboro DEM, 20 s of the default source fill thousands of pixels
    # about the image's centre (measured 4680; a view of 0.3 of the DEM's half-diagonal showed
    # 122), and on the 400 m volcano the water still reads (measured 3961).
    run wgs data/jacksboro_fault_dem_wgs84.tif --headless --seconds 20 --view sources --screenshot "$TMP/wgs.png"
    run volcano "$DEM" --headless --seconds 20 --view sources --screenshot "$TMP/volcano.png"
    keep wgs.png volcano.png
    $PNG water "$TMP/wgs.png" 640 360 300 --min 1500 || fail "the sources' view of the WGS84 DEM does not show its water"
    $PNG water "$TMP/volcano.png" 640 360 300 --min 1500 || fail "the sources' view of the volcano does not show its water" ;;

  click)
    # --click at the centre of the image places a source on the terrain through the PickHandler.
    run click "$DEM" --headless --frames 30 --click 640,360 --stats "$TMP/stats.json"
    n=$(grep -c '^source placed at ' "$TMP/click.out")
    [ "$n" -eq 1 ] || fail "expected one 'source placed at' line, got $n"
    python3 - "$TMP/stats.json" <<'PY' || fail "stats"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["particles"] > 0, "no particles"
assert len(s["sources"]) == 1, "sources: %s" % s["sources"]
assert s["stage_ms"]["surface"] == 0, "no image was asked for, yet a surface was built"
assert s["stage_ms"]["render"] > 0, "no frame was drawn for the click"
print("stats ok: particles", s["particles"], "source", s["sources"][0]["x"], s["sources"][0]["y"])
PY
    ;;

  roughness_colours)
    # A Manning's n map (an ASCII grid on the DEM's own coordinates) over the west half of the
    # crater DEM, n = 0.05; the east half has none (the scene's n = 0). Coloured by roughness
    # (render.terrain_colour), the west is dark green and the east pale; by elevation it is not.
    { echo "ncols 44"; echo "nrows 61"; echo "xllcorner 0"; echo "yllcorner 0"; echo "cellsize 10";
      for ((r = 0; r < 61; r++)); do line=""; for ((c = 0; c < 44; c++)); do line+="0.05 "; done; echo "$line"; done; } > "$TMP/n.asc"
    run rough "$DEM" --headless --no-source --frames 0 --view dem --set "terrain.manning_raster=$TMP/n.asc" \
        --set render.terrain_colour=roughness --screenshot "$TMP/rough.png"
    run elev "$DEM" --headless --no-source --frames 0 --view dem --set "terrain.manning_raster=$TMP/n.asc" \
        --screenshot "$TMP/elev.png"
    keep rough.png elev.png
    read -r wr wg wb < <($PNG mean "$TMP/rough.png" 420 420 25)   # west of the crater
    read -r er eg eb < <($PNG mean "$TMP/rough.png" 860 420 25)   # east of it
    read -r xr xg xb < <($PNG mean "$TMP/elev.png" 420 420 25)
    echo "roughness colours: west $wr $wg $wb, east $er $eg $eb; elevation colours west $xr $xg $xb"
    python3 - "$wr" "$wg" "$wb" "$er" "$eg" "$eb" "$xr" "$xg" "$xb" <<'PY' || fail "roughness colours"
import sys
wr, wg, wb, er, eg, eb, xr, xg, xb = map(float, sys.argv[1:])
lum = lambda r, g, b: 0.299 * r + 0.587 * g + 0.114 * b
assert wg > wr + 15 and wg > wb + 15, "the rough west is not green"
assert lum(wr, wg, wb) < 0.6 * lum(er, eg, eb), "the rough west is not darker than the smooth east"
assert eg - er < 15 and lum(er, eg, eb) > 110, "the smooth east is not pale"
assert abs(xr - wr) + abs(xg - wg) + abs(xb - wb) > 60, "the elevation colours look like the roughness ones"
PY
    ;;

  footprint)
    # render.footprint max_depth (key w): the Maunga Whau thin flow of gpu_aniso_thin_flow after
    # 10 s with and without the footprint. The flow is mostly scattered drops, few pixels of
    # surface; the footprint tints every cell its water crossed, so the square about the centre
    # that holds the flow has many more water-coloured pixels (measured 10 673 vs 525), and away
    # from the flow (outside it, below the Hud's text) the two images are the same terrain. On
    # the gpu device it is refused before anything runs, exit 2, naming the key.
    A=(data/volcano_maungawhau_10m.asc --headless --source 378,307 --frames 300 --width 640 --height 360)
    run plain "${A[@]}" --screenshot "$TMP/plain.png"
    run foot "${A[@]}" --set render.footprint=max_depth --screenshot "$TMP/foot.png"
    keep plain.png foot.png
    PYTHONPATH="$SRC/tests/render" python3 - "$TMP/plain.png" "$TMP/foot.png" <<'PY' || fail "the footprint"
import sys
import pngstats as ps
a, b = ps.read_png(sys.argv[1]), ps.read_png(sys.argv[2])
pw, fw = ps.water_count(a, 320, 190, 140), ps.water_count(b, 320, 190, 140)
w, h, pa = a
pb = b[2]
far = [(x, y) for y in range(70, h - 30, 2) for x in range(0, 460, 2) if abs(x - 320) > 140 or abs(y - 190) > 140]
differ = sum(1 for x, y in far if sum(abs(i - j) for i, j in zip(pa[y][x], pb[y][x])) > 30)
print("water pixels about the centre: %d with the footprint, %d without; far from it %d of %d differ"
      % (fw, pw, differ, len(far)))
assert pw > 100, "the plain image shows no water"
assert fw >= 3 * pw, "the footprint adds too little: %d against %d" % (fw, pw)
assert differ <= 0.01 * len(far), "the footprint changed the terrain away from the flow"
PY
    timeout 50 "$EXE" "${A[@]}" --gpu --set render.footprint=max_depth --screenshot "$TMP/gpu.png" \
        >"$TMP/gpu.out" 2>"$TMP/gpu.err" </dev/null
    rc=$?
    cat "$TMP/gpu.err"
    [ "$rc" -eq 2 ] || fail "the gpu device with a footprint exited $rc, not 2"
    grep -q "render.footprint" "$TMP/gpu.err" || fail "the refusal does not name render.footprint"
    [ ! -e "$TMP/gpu.png" ] || fail "a refused run wrote its screenshot"
    ;;

  imagery)
    # An RGB image in another CRS (geographic WGS84) over the UTM Jacksboro DEM: green with a red
    # square on UTM 740..752 km E, 4047..4059 km N (made in UTM, then warped to lon/lat by
    # gdalwarp). Draped (--imagery), the square is red on screen over those DEM cells, the
    # terrain around it green; without the image that spot has the elevation ramp's colours.
    UTM=data/jacksboro_utm16n_90m.tif
    python3 - "$TMP/sq.ppm" <<'PY'
import sys
w, h = 344, 363  # 90 m pixels over the DEM's extent (730939 .. 761899 E, 4036556 .. 4069226 N)
rows = []
for r in range(h):
    y = 4069226.162 - (r + 0.5) * 90.0
    row = bytearray()
    for c in range(w):
        x = 730939.219 + (c + 0.5) * 90.0
        row += bytes((230, 20, 20) if 740000 < x < 752000 and 4047000 < y < 4059000 else (40, 150, 60))
    rows.append(bytes(row))
open(sys.argv[1], "wb").write(b"P6 %d %d 255\n" % (w, h) + b"".join(rows))
PY
    gdal_translate -q -a_srs EPSG:32616 -a_ullr 730939.219 4069226.162 761899.219 4036556.162 "$TMP/sq.ppm" "$TMP/sq_utm.tif" ||
      fail "gdal_translate"
    gdalwarp -q -t_srs EPSG:4326 -r near "$TMP/sq_utm.tif" "$TMP/sq_ll.tif" || fail "gdalwarp"
    gdalsrsinfo -o epsg "$TMP/sq_ll.tif" | grep -q 4326 || fail "the test image is not in EPSG:4326"
    run img "$UTM" --headless --no-source --frames 0 --view dem --imagery "$TMP/sq_ll.tif" --screenshot "$TMP/img.png"
    grep -q "imagery raster" "$TMP/img.err" || fail "no note about the imagery"
    run elev "$UTM" --headless --no-source --frames 0 --view dem --screenshot "$TMP/elev.png"
    keep img.png elev.png
    # the square's screen position (the --view dem camera: the DEM's centre at the image's
    # centre, north up: the square spans 29 .. 68 % of the DEM west to east and 31 .. 67 % north
    # to south, about x 490 .. 770, y 260 .. 470 in this view) and two points of the DEM off it
    read -r sr sg sb < <($PNG mean "$TMP/img.png" 630 365 8)
    read -r wr wg wb < <($PNG mean "$TMP/img.png" 400 400 8)
    read -r er eg eb < <($PNG mean "$TMP/img.png" 880 400 8)
    read -r xr xg xb < <($PNG mean "$TMP/elev.png" 630 365 8)
    echo "imagery: square $sr $sg $sb, west $wr $wg $wb, east $er $eg $eb; without it $xr $xg $xb"
    python3 - "$sr" "$sg" "$sb" "$wr" "$wg" "$wb" "$er" "$eg" "$eb" "$xr" "$xg" "$xb" <<'PY' || fail "imagery colours"
import sys
sr, sg, sb, wr, wg, wb, er, eg, eb, xr, xg, xb = map(float, sys.argv[1:])
assert sr > sg + 80 and sr > sb + 80, "the square is not red"
assert wg > wr + 40 and eg > er + 40, "the image around the square is not green"
assert not (xr > xg + 80 and xr > xb + 80), "the terrain is red without the image"
PY
    # the red pixels: a compact patch around that spot, none far from it
    read -r n mx my x0 x1 < <($PNG where "$TMP/img.png" 0 0 1279 719 230 20 20 60)
    echo "red pixels: $n, centre $mx $my, x $x0 .. $x1"
    python3 -c "import sys; n, mx, my = map(float, sys.argv[1:4]); sys.exit(0 if n > 2000 and abs(mx - 630) < 50 and abs(my - 365) < 50 else 1)" \
      "$n" "$mx" "$my" || fail "the red square is not where its DEM cells are" ;;

  bad_options)
    # Bad viewer options exit 2 with a message naming the value.
    check "--click" --click 12
    check "--click" --click 10,abc
    check "--click" --click 5000,10
    check "/no/such/folder/x.png" --screenshot /no/such/folder/x.png
    check "width" --width 0
    check "height" --height 100000 ;;

  window_gl_forwarding)
    # GISFLUID_GL_FORWARD=1 (GlDispatch.h): the window's OSG calls go through a libglapi table of
    # ours, set after realize and again at each draw (here, on Mesa's GLX, a copy of the
    # window context's own table: glvnd's glXGetProcAddress entries dispatch through libglapi
    # themselves). The window on the DEM with and without it: the same terrain on the screen
    # (import of the root window; below the Hud's text, whose FPS line differs, at most 0.5 % of
    # the pixels differ, measured 0), the forced run says it forwarded and that the table was
    # still set at the end of every draw; the plain run installs none.
    start_xvfb
    for mode in plain forced; do
      if [ "$mode" = forced ]; then export GISFLUID_GL_FORWARD=1; else unset GISFLUID_GL_FORWARD; fi
      start_window $mode "$SRC/$DEM" --no-source --frames 3000 --view dem
      sleep 3
      import -window root -depth 8 "PNG24:$TMP/$mode.png" || fail "import ($mode) failed"
      xdotool key --window "$wid" Escape
      wait "$GPID"; rc=$?; GPID=""
      cat "$TMP/$mode.out" "$TMP/$mode.err" | grep -v '^  ' | sed "s/^/[$mode] /"
      [ "$rc" -eq 0 ] || fail "the $mode window exited $rc"
      for _ in $(seq 50); do xdotool search --name gisfluid >/dev/null 2>&1 || break; sleep 0.1; done
    done
    unset GISFLUID_GL_FORWARD
    keep plain.png forced.png
    grep -q "OSG's GL calls forwarded to the window's context" "$TMP/forced.err" || fail "the forced run did not forward"
    grep -q "OSG's GL calls forwarded" "$TMP/plain.err" && fail "the plain run forwarded (Mesa's GLX needs no table)"
    line=$(grep "GL forwarding: " "$TMP/forced.err") || fail "the forced run did not count its draws"
    python3 - "$line" <<'PY' || fail "the table was not set through the draws"
import re, sys
draws, again, end = map(int, re.search(r"(\d+) draws; .* start of (\d+), .* end of (\d+)", sys.argv[1]).groups())
assert draws > 10 and end == draws, (draws, again, end)
PY
    same_image "$TMP/forced.png" "$TMP/plain.png" 0 70 640 370 0.005 || fail "the forced window does not show the plain one's terrain"
    ;;

  gpu_window_gl_forwarding)
    # The GPU window (GLX passes on the window's share list, made current in each update
    # traversal) with GISFLUID_GL_FORWARD=1 and without: 10 recorded frames of the dam break
    # each; frames 1, 5 and 10 show the same water (pixels below the Hud's text, whose recording
    # line names another folder: at most 0.5 % differ, measured 0; water within 1 %, measured
    # equal). The forced run set its table again at the start of every draw (the passes' context
    # replaced it) and it was still set at their end.
    start_xvfb
    for mode in plain forced; do
      (cd "$TMP" && if [ "$mode" = forced ]; then export GISFLUID_GL_FORWARD=1; fi
       LP_NUM_THREADS=2 exec timeout 120 "$EXE" "$SRC/data/scenes/dam_break_box.json" --gpu \
        --set fluid.method=wcsph --set fluid.particle_radius=0.02 --set terrain.bed_friction=none \
        --width 640 --height 400 --frames 10 --record "$TMP/$mode" --stats "$TMP/$mode.json" >"$TMP/$mode.out" 2>"$TMP/$mode.err" </dev/null) &
      GPID=$!
      wait "$GPID"; rc=$?; GPID=""
      sed "s/^/[$mode] /" "$TMP/$mode.err"
      [ "$rc" -eq 0 ] || fail "the $mode gpu window exited $rc"
      grep -q "glx, sharing the window's objects" "$TMP/$mode.err" || fail "the $mode run was not in a GPU window"
      grep -q "recorded 10 frames to $TMP/$mode/" "$TMP/$mode.err" || fail "the $mode window did not record 10 frames"
    done
    grep -q "OSG's GL calls forwarded to the window's context" "$TMP/forced.err" || fail "the forced run did not forward"
    grep -q "OSG's GL calls forwarded" "$TMP/plain.err" && fail "the plain run forwarded"
    line=$(grep "GL forwarding: " "$TMP/forced.err") || fail "the forced run did not count its draws"
    python3 - "$line" <<'PY' || fail "the table was not set through the draws"
import re, sys
draws, again, end = map(int, re.search(r"(\d+) draws; .* start of (\d+), .* end of (\d+)", sys.argv[1]).groups())
assert draws >= 10 and end == draws, (draws, again, end)
PY
    for k in 000001 000005 000010; do
      cp "$TMP/forced/frame_$k.png" "$TMP/forced_$k.png"; cp "$TMP/plain/frame_$k.png" "$TMP/plain_$k.png"
      keep forced_$k.png plain_$k.png
      same_image "$TMP/forced_$k.png" "$TMP/plain_$k.png" 0 90 640 370 0.005 || fail "frame $k: the forced window's water is not the plain one's"
      w=$($PNG water "$TMP/forced_$k.png" | sed 's/water pixels: \([0-9]*\).*/\1/')
      [ "$w" -gt 500 ] || fail "frame $k: little water with forwarding forced ($w pixels)"
    done
    python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert s['gpu']['context']=='glx' and s['gpu']['readbacks']==0 and s['particles']==700, s['gpu']" \
      "$TMP/forced.json" || fail "stats"
    ;;

  gpu_egl_gl_forwarding)
    # The headless EGL drawing context (GISFLUID_GPU_CONTEXT=egl, as gpu_egl_screenshot) with
    # GISFLUID_GL_FORWARD=1 and without: the forced run says its table is set (on Mesa's EGL a copy
    # of the context's own), and its screenshot is the plain one's (measured 0 of 153600 pixels
    # differ; at most 0.5 %; water within 1 %, measured equal: 10513).
    B=(data/scenes/dam_break_box.json --headless --set fluid.method=wcsph --set fluid.particle_radius=0.02
       --set terrain.bed_friction=none --width 480 --height 320 --frames 15 --gpu)
    GISFLUID_GPU_CONTEXT=egl run plain "${B[@]}" --screenshot "$TMP/plain.png"
    GISFLUID_GPU_CONTEXT=egl GISFLUID_GL_FORWARD=1 run forced "${B[@]}" --screenshot "$TMP/forced.png"
    keep plain.png forced.png
    grep -q "OSG's GL calls forwarded to the egl drawing context" "$TMP/forced.err" || fail "the forced run did not forward"
    grep -q "OSG's GL calls forwarded" "$TMP/plain.err" && fail "the plain run forwarded (Mesa's EGL needs no table)"
    grep -q "images drawn through egl" "$TMP/forced.err" || fail "the forced run did not draw through egl"
    same_image "$TMP/forced.png" "$TMP/plain.png" 0 0 480 320 0.005 || fail "the forced EGL image is not the plain one"
    w=$($PNG water "$TMP/forced.png" | sed 's/water pixels: \([0-9]*\).*/\1/')
    [ "$w" -gt 1000 ] || fail "little water with forwarding forced ($w pixels)"
    ;;

  gpu_window_record)
    # --gpu --record in a real window under Xvfb: each drawn frame of the GPU's water (drawn from
    # its buffers in the GLX window) is recorded, as on the cpu device; the window ends after
    # --frames. 30 frames of the dam break: 30 PNGs, water in the first and the last, and the
    # water has moved between them (its sprite-blue x extent 20 px wider or more).
    start_xvfb
    (cd "$TMP" && LP_NUM_THREADS=2 exec timeout 120 "$EXE" "$SRC/data/scenes/dam_break_box.json" --gpu \
      --set fluid.method=wcsph --set fluid.particle_radius=0.02 --set terrain.bed_friction=none \
      --width 640 --height 400 --frames 30 --record "$TMP/rec" --stats "$TMP/win.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win.err" | sed 's/^/[window] /'
    [ "$rc" -eq 0 ] || fail "the viewer exited $rc"
    grep -q "glx, sharing the window's objects" "$TMP/win.err" || fail "the run was not in a GPU window"
    grep -q "recorded 30 frames to $TMP/rec/" "$TMP/win.err" || fail "the window did not record 30 frames"
    n=$(ls "$TMP/rec" | grep -c '^frame_.*\.png$')
    [ "$n" -eq 30 ] || fail "expected 30 frames, found $n"
    cp "$TMP/rec/frame_000001.png" "$TMP/first.png"; cp "$TMP/rec/frame_000030.png" "$TMP/last.png"
    keep first.png last.png
    a=$($PNG where "$TMP/first.png" 0 0 639 399 25 90 215 60); b=$($PNG where "$TMP/last.png" 0 0 639 399 25 90 215 60)
    echo "sprite-blue (count mean_x mean_y min_x max_x): frame 1 $a | frame 30 $b"
    python3 - $a $b <<'PY' || fail "the recorded frames do not show the water moving"
import sys
a, b = [list(map(float, sys.argv[1 + 5 * k:6 + 5 * k])) for k in range(2)]
assert a[0] > 500 and b[0] > 500, "little water: %d, %d px" % (a[0], b[0])
assert (b[4] - b[3]) >= (a[4] - a[3]) + 20, "x extent %d then %d" % (a[4] - a[3], b[4] - b[3])
PY
    python3 -c "import json,sys; s=json.load(open(sys.argv[1])); assert s['gpu']['context']=='glx' and s['gpu']['readbacks']==0 and s['particles']==700, s['gpu']" \
      "$TMP/win.json" || fail "stats"
    ;;

  gpu_window)
    # --gpu in a real window under Xvfb (GpuWindow.h): the steps run in a GLX core 4.5 context on
    # the window's share list (llvmpipe here), the water is drawn from the solver's buffers. A
    # click on the terrain places a source through the CPU Simulation beside the GPU run, and the
    # window then shows water; p pauses (two shots a second apart have the same water), r
    # resets (no water while paused), p resumes (water again); c writes a screenshot with water;
    # the stats say device gpu, context glx, and no particle came back for a frame (readbacks 0;
    # the emission's inlet query is counted apart, at most one a step).
    start_xvfb
    # one client stays connected for the whole case: Xvfb resets when its last client leaves, and
    # the second window must not find the server mid-reset (it would run headless on OSMesa)
    xdotool search --sync --name "no such window: holds the display" >/dev/null 2>&1 &
    HOLD=$!
    (cd "$TMP" && LP_NUM_THREADS=2 exec timeout 170 "$EXE" "$SRC/$DEM" --gpu --no-source --frames 3000 --view dem \
      --width 960 --height 540 --set fluid.method=wcsph --set terrain.bed_friction=none \
      --set emission.default_discharge=300 --stats "$TMP/win.json" >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window win
    sleep 3
    import -window root -depth 8 "PNG24:$TMP/before.png" || fail "import (before) failed"
    b=$($PNG water "$TMP/before.png" | sed 's/water pixels: \([0-9]*\).*/\1/')
    [ "$b" -eq 0 ] || fail "water before the click ($b pixels)"
    xdotool mousemove 480 270 click 1
    # the water's pixels around the click (the water legend's blue, right of x = 720, left out);
    # measured here: about 70 px of surface a few seconds after the click in this whole-DEM view
    AROUND="480 300 200"
    for _ in $(seq 50); do grep -q '^source placed at ' "$TMP/win.out" && break; sleep 0.2; done
    grep -q '^source placed at ' "$TMP/win.out" || { cat "$TMP/win.err"; fail "the click placed no source"; }
    seen=""
    for i in $(seq 40); do
      sleep 1
      import -window root -depth 8 "PNG24:$TMP/after.png" || fail "import (after) failed"
      if $PNG water "$TMP/after.png" $AROUND --min 20 >"$TMP/water.txt"; then seen=$i; break; fi
    done
    cat "$TMP/water.txt"
    [ -n "$seen" ] || { cat "$TMP/win.err"; fail "no water in the gpu window after the click"; }
    echo "water ${seen} s after the click"
    water() { $PNG water "$TMP/$1.png" $AROUND | sed 's/water pixels: \([0-9]*\).*/\1/'; }
    shot() { import -window root -depth 8 "PNG24:$TMP/$1.png" || fail "import ($1) failed"; }
    xdotool key --window "$wid" p; sleep 1.5; shot paused1; sleep 1.5; shot paused2
    p1=$(water paused1); p2=$(water paused2)
    xdotool key --window "$wid" r; sleep 1.5; shot reset
    r0=$(water reset)
    xdotool key --window "$wid" p
    resumed=""
    for i in $(seq 30); do
      sleep 1; shot resumed
      if $PNG water "$TMP/resumed.png" $AROUND --min 20 >/dev/null; then resumed=$i; break; fi
    done
    # f aims the camera at the water from a sample of the GPU's positions: paused, the same
    # water fills more of the view (the whole-DEM view's water legend, right of x = 720, left out)
    WIDE="400 270 300"
    xdotool key --window "$wid" p; sleep 1.5; shot unfocused
    xdotool key --window "$wid" f; sleep 1.5; shot focused
    xdotool key --window "$wid" p
    u0=$($PNG water "$TMP/unfocused.png" $WIDE | sed 's/water pixels: \([0-9]*\).*/\1/')
    f0=$($PNG water "$TMP/focused.png" $WIDE | sed 's/water pixels: \([0-9]*\).*/\1/')
    xdotool key --window "$wid" c
    for _ in $(seq 50); do [ -s "$TMP/gisfluid-screenshot-001.png" ] && break; sleep 0.2; done
    xdotool key --window "$wid" Escape
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win.out" "$TMP/win.err" | sed 's/^/[window] /'
    keep before.png after.png paused1.png reset.png resumed.png unfocused.png focused.png gisfluid-screenshot-001.png
    echo "water pixels before f $u0, after f $f0"
    [ "$f0" -ge $((3 * u0)) ] && [ "$f0" -gt 200 ] || fail "f did not aim the camera at the water ($u0 then $f0 pixels)"
    echo "water pixels: paused $p1 then $p2; after r (paused) $r0; again ${resumed:-never} s after p"
    [ "$rc" -eq 0 ] || fail "the viewer exited $rc"
    [ "$p1" -gt 0 ] && [ "$p1" -eq "$p2" ] || fail "p did not pause the water ($p1 vs $p2 pixels)"
    [ "$r0" -eq 0 ] || fail "r did not remove the water ($r0 pixels after it)"
    [ -n "$resumed" ] || fail "no water again after p resumed"
    $PNG water "$TMP/gisfluid-screenshot-001.png" $AROUND --min 20 || fail "no water in the c key's screenshot"
    grep -q "fluid.device gpu: .*(glx, sharing the window's objects)" "$TMP/win.err" || fail "no note of the glx context"
    python3 - "$TMP/win.json" <<'PY' || fail "stats"
import json, sys
s = json.load(open(sys.argv[1]))
g = s["gpu"]
print("stats: device %s, context %s, renderer %s, readbacks %d, inlet reads %d in %d steps, %d particles, "
      "%d emitted, window frames %d" % (s["fluid"]["device"], g["context"], g["renderer"], g["readbacks"],
      g["inlet_reads"], s["steps"], s["particles"], s["emitted"], s["window_frames_drawn"]))
assert s["fluid"]["device"] == "gpu" and g["context"] == "glx", (s["fluid"], g)
assert g["readbacks"] == 0, "particle read-backs in the window: %d" % g["readbacks"]
assert g["inlet_reads"] <= s["steps"], "more inlet reads than steps"
assert s["emitted"] > 0 and s["particles"] > 0, s
assert s["nan_particles"] == 0 and s["below_terrain"] == 0, s
PY
    # The window's run is the headless run: the same source for 63 frames (2.1 s), the window
    # ending by itself (--frames), then headless: particles, emitted and steps within 2 %
    # (single-precision sums in another order; measured equal here: 630, 630, 776).
    B=(--gpu --source 435.58,287.46 --frames 63 --set fluid.method=wcsph --set terrain.bed_friction=none
       --set emission.default_discharge=300)
    (cd "$TMP" && LP_NUM_THREADS=2 exec timeout 120 "$EXE" "$SRC/$DEM" "${B[@]}" --width 640 --height 400 \
      --stats "$TMP/win63.json" >"$TMP/win63.out" 2>"$TMP/win63.err" </dev/null) &
    GPID=$!
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win63.out" "$TMP/win63.err" | sed 's/^/[window 63] /'
    [ "$rc" -eq 0 ] || fail "the 63-frame gpu window exited $rc"
    kill "$HOLD" 2>/dev/null
    run head63 "$DEM" --headless "${B[@]}" --stats "$TMP/head63.json"
    python3 - "$TMP/win63.json" "$TMP/head63.json" <<'PY' || fail "the window's GPU run is not the headless one"
import json, sys
w, h = (json.load(open(p)) for p in sys.argv[1:3])
print("window: %d particles, %d emitted, %d steps, %d frames drawn, context %s; headless: %d, %d, %d, context %s"
      % (w["particles"], w["emitted"], w["steps"], w["window_frames_drawn"], w["gpu"]["context"],
         h["particles"], h["emitted"], h["steps"], h["gpu"]["context"]))
assert w["gpu"]["context"] == "glx" and h["gpu"]["context"] in ("osmesa", "egl")
assert not w["interrupted"] and w["frames"] == 63, (w["interrupted"], w["frames"])
assert w["gpu"]["readbacks"] == 0, w["gpu"]
for k in ("particles", "emitted", "steps"):
    assert abs(w[k] - h[k]) <= 0.02 * h[k], "%s: window %d, headless %d" % (k, w[k], h[k])
PY
    ;;

  xvfb_window)
    # A real window under Xvfb: it opens, a synthetic click on the terrain places a source, and
    # the window's screenshot then shows water (blue pixels that were not there before the click).
    start_xvfb
    # --frames bounds the window's life (it ends by itself), timeout guards it; the test closes
    # it earlier with a real Esc key press once it has seen the water.
    # (run from $TMP: the c key writes its screenshot into the working folder)
    (cd "$TMP" && exec timeout 100 "$EXE" "$SRC/$DEM" --no-source --frames 3000 --view dem --width 960 --height 540 \
      --set emission.default_discharge=300 >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window
    sleep 2
    import -window root -depth 8 "PNG24:$TMP/before.png" || fail "import (before) failed"
    $PNG info "$TMP/before.png"
    b=$($PNG water "$TMP/before.png" | sed 's/water pixels: \([0-9]*\).*/\1/')
    [ "$b" -eq 0 ] || fail "water before the click ($b pixels)"
    xdotool mousemove 480 270 click 1
    for _ in $(seq 50); do grep -q '^source placed at ' "$TMP/win.out" && break; sleep 0.2; done
    grep -q '^source placed at ' "$TMP/win.out" || { cat "$TMP/win.err"; fail "the click placed no source"; }
    seen=""
    for i in $(seq 30); do
      sleep 1
      import -window root -depth 8 "PNG24:$TMP/after.png" || fail "import (after) failed"
      if $PNG water "$TMP/after.png" --min 100 >"$TMP/water.txt"; then seen=1; break; fi
    done
    cat "$TMP/water.txt"
    keep before.png after.png
    # Keys: the help overlay, particles view, terrain coloured by roughness (g), the overlay
    # hidden again (its dark panel lies over the terrain read below), a screenshot (c), then Esc
    # closes the window.
    for k in h m g h c; do xdotool key --window "$wid" "$k"; sleep 0.5; done
    for _ in $(seq 50); do [ -s "$TMP/gisfluid-screenshot-001.png" ] && break; sleep 0.2; done
    xdotool key --window "$wid" Escape
    wait "$GPID"; rc=$?; GPID=""
    cat "$TMP/win.out" "$TMP/win.err" | sed 's/^/[window] /'
    [ -n "$seen" ] || fail "no water in the window after the click"
    [ "$rc" -eq 0 ] || fail "the viewer exited $rc"
    [ -s "$TMP/gisfluid-screenshot-001.png" ] || fail "the c key wrote no screenshot"
    $PNG info "$TMP/gisfluid-screenshot-001.png" || fail "the c key's screenshot is not a PNG"
    $PNG water "$TMP/gisfluid-screenshot-001.png" --min 50 || fail "no water in the c key's screenshot (particles view)"
    keep gisfluid-screenshot-001.png
    # the g key: the crater has no roughness map and a smooth bed (n = 0), so it is pale now
    read -r cr cg cb < <($PNG mean "$TMP/gisfluid-screenshot-001.png" 300 420 12)
    echo "terrain after g: $cr $cg $cb"
    python3 -c "import sys; r, g, b = map(float, sys.argv[1:]); sys.exit(0 if g - r < 15 and 0.299 * r + 0.587 * g + 0.114 * b > 110 else 1)" \
      "$cr" "$cg" "$cb" || fail "the g key did not colour the terrain by its (smooth) roughness" ;;

  window_wheel_zoom)
    # The start view frames the whole DEM (the background shows round it), wheel up (X button 4)
    # zooms in (the terrain fills more of the window: less background), wheel down zooms out.
    start_xvfb
    (cd "$TMP" && exec timeout 100 "$EXE" "$SRC/$DEM" --no-source --frames 3000 --width 960 --height 540 \
      >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window
    sleep 2
    shot() { import -window root -depth 8 "PNG24:$TMP/$1.png" || fail "import ($1) failed"; }
    # the clear colour (0.55, 0.62, 0.70) in the window's 960 x 540 corner of the screen
    bg() { $PNG crop_share "$TMP/$1.png" 960 540 140 158 178 3; }
    shot start
    b0=$(bg start)
    # the DEM's four sides: the window's left and right columns and the rows between the Hud's
    # lines are background where the whole DEM is in view
    edges=$($PNG edges_bg "$TMP/start.png" 960 540 140 158 178 3)
    echo "start view: background share $b0, edges background $edges"
    xdotool mousemove 480 270; sleep 0.3
    for _ in 1 2 3; do xdotool click 4; sleep 0.3; done
    sleep 1.5; shot wheel_up
    b1=$(bg wheel_up)
    for _ in 1 2 3 4 5 6; do xdotool click 5; sleep 0.3; done
    sleep 1.5; shot wheel_down
    b2=$(bg wheel_down)
    echo "background share: start $b0, after 3 x wheel up $b1, after 6 x wheel down $b2"
    keep start.png wheel_up.png wheel_down.png
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    python3 -c "import sys; b0, b1, b2, e = map(float, sys.argv[1:]); sys.exit(0 if b0 > 0.1 and e > 0.98 and b1 < b0 - 0.05 and b2 > b1 + 0.05 else 1)" \
      "$b0" "$b1" "$b2" "$edges" || fail "wheel up did not zoom in or wheel down out, or the start view cut the DEM" ;;

  window_default_water)
    # A bare DEM in a window: the default source at the DEM's centre, water from the first
    # frames, without a click.
    start_xvfb
    (cd "$TMP" && exec timeout 100 "$EXE" "$SRC/$DEM" --frames 3000 --width 960 --height 540 \
      >"$TMP/win.out" 2>"$TMP/win.err" </dev/null) &
    GPID=$!
    wait_window
    seen=""
    # (measured: about 30 water pixels after 9 s of wall time here, 27 s simulated, 935
    # particles: 50 m^3/s in the whole-DEM view is a thin stream)
    for i in $(seq 15); do
      sleep 1
      import -window root -depth 8 "PNG24:$TMP/shot.png" || fail "import failed"
      if $PNG water "$TMP/shot.png" --min 20 >"$TMP/water.txt"; then seen=$i; break; fi
    done
    cat "$TMP/water.txt"
    keep shot.png
    xdotool key --window "$wid" Escape
    wait "$GPID"; GPID=""
    cat "$TMP/win.out" "$TMP/win.err" | sed 's/^/[window] /'
    grep -q "no source given: one at the DEM's centre" "$TMP/win.err" || fail "no note of the default source"
    [ -n "$seen" ] || fail "no water in the window within 15 s without a click"
    echo "water after ${seen} s" ;;

  sea_level)
    # terrain.sea_level: the terrain at or below it is drawn sea-coloured (display only). A DEM
    # whose lowest cells are exactly 0 next to nodata (a clipped sea) gets a note suggesting it.
    python3 - "$TMP/coast.asc" <<'PY'
import sys
n = 60
with open(sys.argv[1], "w") as f:
    f.write("ncols %d\nnrows %d\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n" % (n, n))
    for r in range(n):
        # west: 10 columns of nodata (the sea left out), then 15 of 0 m (the sea clipped to 0),
        # then land rising to the east
        row = ["-9999" if c < 10 else "0" if c < 25 else "%g" % (2.0 * (c - 24)) for c in range(n)]
        f.write(" ".join(row) + "\n")
PY
    run plain "$TMP/coast.asc" --no-source --frames 1 --view dem --screenshot "$TMP/plain.png" --headless --width 640 --height 360 --stats "$TMP/plain.json"
    grep -q "terrain.sea_level=0" "$TMP/plain.err" || fail "no note suggesting terrain.sea_level 0"
    python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); sys.exit(0 if any("terrain.sea_level=0" in n for n in s["notes"]) else 1)' "$TMP/plain.json" ||
      fail "the note is not in --stats notes"
    run sea "$TMP/coast.asc" --no-source --frames 1 --view dem --set terrain.sea_level=0 --screenshot "$TMP/sea.png" --headless --width 640 --height 360
    grep -q "terrain.sea_level=0" "$TMP/sea.err" && fail "the note came although terrain.sea_level is set"
    keep plain.png sea.png
    # the sea colour (0.30, 0.50, 0.56): none without the key, a good part of the DEM with it
    # (15 of its 50 valid columns are at 0), and it is not counted as water
    p=$($PNG share "$TMP/plain.png" 77 128 143 4); q=$($PNG share "$TMP/sea.png" 77 128 143 4)
    echo "sea-coloured share: without sea_level $p, with $q"
    python3 -c "import sys; p, q = map(float, sys.argv[1:]); sys.exit(0 if p < 0.001 and q > 0.05 else 1)" "$p" "$q" ||
      fail "terrain.sea_level did not draw the sea"
    $PNG water "$TMP/sea.png" --min 1 >/dev/null && fail "the sea reads as water"
    # the land east of the coast keeps its colours
    read -r lr lg lb < <($PNG mean "$TMP/sea.png" 420 200 6)
    echo "land: $lr $lg $lb"
    python3 -c "import sys; r, g, b = map(float, sys.argv[1:]); sys.exit(0 if not (abs(r-77) < 6 and abs(g-128) < 6 and abs(b-143) < 6) else 1)" \
      "$lr" "$lg" "$lb" || fail "the land is drawn as sea" ;;

  *) echo "unknown case $CASE"; exit 1 ;;
esac
echo "PASS: $CASE"
