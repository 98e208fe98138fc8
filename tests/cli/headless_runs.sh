#!/usr/bin/env bash
# Headless runs on the bundled real DEMs: they finish with exit 0, and their --stats hold
# particles > 0, below_terrain 0 and nan_particles 0 (the acceptance run).
# usage: headless_runs.sh CASE GISFLUID SOURCE_DIR BINARY_DIR
set -uo pipefail
CASE="$1"; EXE="$2"; SRC="$3"; BIN="$4"
TMP="$(mktemp -d)"; trap 'rm -rf "$TMP"' EXIT
cd "$SRC"
check='import json,sys
s=json.load(open(sys.argv[1])); want=sys.argv[2:]
for k in ["particles","emitted","removed_outside","guard_corrections","below_terrain","nan_particles",
          "max_density_ratio","steps","sim_time_s","wall_s","stage_ms"]:
    assert k in s, "missing key "+k
for k in ["neighbors","density","pressure","forces","terrain","integrate","surface","render","results"]:
    assert k in s["stage_ms"], "missing stage_ms."+k
assert s["stage_ms"]["results"] == 0, "a headless run without GIS outputs recorded results"
assert s["particles"] > 0, "no particles"
assert s["below_terrain"] == 0, "below_terrain %d" % s["below_terrain"]
assert s["nan_particles"] == 0, "nan_particles %d" % s["nan_particles"]
assert s["stage_ms"]["surface"] == 0, "a headless run without outputs built a surface"
for w in want:
    k, v = w.split("=")
    got = s
    for part in k.split("."):  # a nested key: terrain.manning_raster_coverage
        got = got[part]
    if isinstance(got, (int, float)) and not isinstance(got, bool):
        assert abs(got - float(v)) <= 1e-6 * max(1.0, abs(float(v))), "%s = %s, expected %s" % (k, got, v)
    else:
        assert str(got) == v, "%s = %s, expected %s" % (k, got, v)
print("stats ok:", {k: s[k] for k in ["particles","emitted","steps","sim_time_s","below_terrain","guard_corrections"]})'
want=()
case "$CASE" in
  geographic_dem_300_frames)
    # The acceptance run: a bare DEM (degrees), one --source, 300 frames, defaults for the rest.
    args=(data/jacksboro_fault_dem_wgs84.tif --source=-84.2526,36.5745 --frames 300); want=(frames=300) ;;
  utm_scene)        args=(data/scenes/jacksboro_utm.json --frames 60) ;;
  wgs84_scene)      args=(data/scenes/jacksboro_wgs84.json --frames 60) ;;
  volcano_scene)    args=(data/scenes/volcano_crater.json --frames 90) ;;
  ascii_grid_bare)  args=(data/volcano_maungawhau_10m.asc --frames 60 --source 430,300,5) ;;
  paper_method)     args=(data/scenes/volcano_crater.json --frames 30 --set fluid.method=paper --set neighbors.method=paper); want=(method=paper neighbor_search=paper) ;;
  seconds)          args=(data/scenes/volcano_crater.json --seconds 2 --set time.frame_dt=0.1); want=(sim_time_s=2 frames=20) ;;
  dfsph_method)     args=(data/volcano_maungawhau_10m.asc --frames 60 --source 430,300,5); want=(method=dfsph iteration_caps=0 speed_clamps=0) ;;  # the default
  wcsph_method)     args=(data/scenes/volcano_crater.json --frames 60 --set fluid.method=wcsph); want=(method=wcsph) ;;
  manning_raster)   # a Manning's n map (an ASCII grid without CRS: on the DEM's own coordinates)
                    # over the west half of the UTM DEM: n = 0.05 there, a DEM scene's default 0.03
                    # elsewhere (k_s = (21.1 x 0.03)^6 m)
    { echo "ncols 20"; echo "nrows 40"; echo "xllcorner 730939.219"; echo "yllcorner 4036556.162";
      echo "cellsize 810"; echo "NODATA_value -9999";
      for ((r = 0; r < 40; r++)); do line=""; for ((c = 0; c < 20; c++)); do line+="0.05 "; done; echo "$line"; done; } > "$TMP/n.asc"
    args=(data/scenes/jacksboro_utm.json --frames 60 --set "terrain.manning_raster=$TMP/n.asc")
    want=(bed_friction=manning bed_roughness_m=0.0643313 "terrain.manning_raster=$TMP/n.asc"
          terrain.bed_roughness_m_max=1.378843) ;;  # (21.1 x 0.05)^6 m
  quiet_bare_dem)   # -q: a DEM without a CRS and no source says nothing at all (the stats still come)
                    args=(data/volcano_maungawhau_10m.asc --frames 30 -q) ;;
  gpu_dam_break)    # --gpu: the whole wcsph step as compute passes (llvmpipe without a GPU), the
                    # box's floor with its default bed, the law of the wall
    export LP_NUM_THREADS=2
    args=(data/scenes/dam_break_box.json --frames 10 --gpu --set fluid.method=wcsph
          --set fluid.particle_radius=0.02)
    want=(fluid.device=gpu method=wcsph sim_time_s=0.2) ;;
  gpu_dam_break_dfsph)  # --gpu with the scene's own dfsph: its Jacobi solves as compute passes,
                        # the box's floor with its default bed, the law of the wall
    export LP_NUM_THREADS=2
    args=(data/scenes/dam_break_box.json --frames 10 --gpu --set fluid.particle_radius=0.02)
    want=(fluid.device=gpu method=dfsph sim_time_s=0.2 iteration_caps=0) ;;
  gpu_source)       # --gpu with a --source on the UTM DEM: the CPU's emission, the Manning bed, removal
    export LP_NUM_THREADS=2
    args=(data/jacksboro_utm16n_90m.tif --source 745834,4051181,20000 --frames 20 --gpu --set fluid.method=wcsph
          --set terrain.nodata=0)
    want=(fluid.device=gpu method=wcsph sim_time_s=0.6666666) ;;
  *) echo "unknown case $CASE"; exit 1 ;;
esac
timeout 280 "$EXE" "${args[@]}" --headless --stats "$TMP/stats.json" >"$TMP/out" 2>"$TMP/err" </dev/null
rc=$?
cat "$TMP/out"; cat "$TMP/err"
[ "$rc" -eq 0 ] || { echo "FAIL: exit $rc"; exit 1; }
if grep -q $'\r' "$TMP/err"; then echo "FAIL: progress line drawn into a pipe"; exit 1; fi
if [ "$CASE" = quiet_bare_dem ]; then
  [ ! -s "$TMP/out" ] && [ ! -s "$TMP/err" ] || { echo "FAIL: -q printed something"; exit 1; }
else
  grep -q "particles" "$TMP/out" || { echo "FAIL: no summary"; exit 1; }
fi
python3 -c "$check" "$TMP/stats.json" "${want[@]}" || { echo "FAIL: stats"; cat "$TMP/stats.json"; exit 1; }
case "$CASE" in gpu_*)
  # the GPU's passes timed on the GPU (GL_TIMESTAMP, GpuProfiler): the density pass counted
  # once a step with water, nonzero stage_ms where the step has passes, the passes' sum within the run's
  # wall time, and the stages the sum of the passes in them (sample_positions is in none)
  python3 -c 'import json,sys
s=json.load(open(sys.argv[1])); case=sys.argv[2]
assert s["gpu"]["timed"] is True, "the gpu run was not timed: %s" % s["gpu"]
assert s["gpu"]["timestamp_bits"] > 0
ms, calls, st = s["gpu_pass_ms"], s["gpu_pass_calls"], s["stage_ms"]
assert set(ms) == set(calls) and ms, "gpu_pass_ms %s, gpu_pass_calls %s" % (ms, calls)
assert all(v >= 0 for v in ms.values()), ms
assert all(c > 0 for c in calls.values()), calls
dens = "dfsph_prepare.comp" if s["method"] == "dfsph" else "density.comp"
# once a step with water (the source case: none in the steps before its first particle)
if case == "gpu_source":
    assert 0 < calls.get(dens, 0) < s["steps"], "%s ran %s times in %d steps" % (dens, calls.get(dens), s["steps"])
else:
    assert calls.get(dens) == s["steps"], "%s ran %s times in %d steps" % (dens, calls.get(dens), s["steps"])
# the reorder: on the step count before a step, every 16 steps (neighbors.reorder_every), one
# permute pass an array that carries a particle (10; dfsph 12 with its two warm starts)
r, arrays = s["gpu"]["reorders"], 12 if s["method"] == "dfsph" else 10
# (wcsph: 16 steps apart at least, at the next build of its neighbour list)
if case == "gpu_source" or s["method"] != "dfsph":
    assert 0 < r <= (s["steps"] + 15) // 16, "%d reorders in %d steps" % (r, s["steps"])
else:
    assert r == (s["steps"] + 15) // 16, "%d reorders in %d steps" % (r, s["steps"])
assert calls.get("permute.comp") == r * arrays, "permute.comp ran %s times for %d reorders" % (calls.get("permute.comp"), r)
# wcsph reads its neighbour list in every step with water, built again now and then; dfsph never
lb, ls = s["gpu"]["list_builds"], s["gpu"]["list_steps"]
if s["method"] == "dfsph":
    assert lb == 0 and ls == 0, (lb, ls)
else:
    assert ls == calls.get(dens) and 0 < lb <= ls, "list built %d times, read in %d steps" % (lb, ls)
    assert r <= lb, "%d reorders, %d list builds: a reorder waits for a build" % (r, lb)
    assert calls.get("list_pairs.comp") == 2 * lb, "list_pairs.comp ran %s times for %d builds" % (calls.get("list_pairs.comp"), lb)
    assert calls.get("grid_refresh.comp", 0) == ls - lb, "grid_refresh.comp ran %s times" % calls.get("grid_refresh.comp")
keys = ["neighbors","density","terrain","integrate","pressure"] + (["emit"] if case == "gpu_source" else [])
for k in keys:
    assert st[k] > 0, "stage_ms.%s = %s on the gpu" % (k, st[k])
total = sum(ms.values())
assert total <= 1000.0 * s["wall_s"], "%.1f ms of passes in a %.3f s run" % (total, s["wall_s"])
staged = sum(st[k] for k in ["neighbors","density","pressure","forces","terrain","integrate","emit","surface"])
assert abs(staged - total) <= 1e-6 * total, "stages %.6f ms, passes %.6f ms" % (staged, total)
top = sorted(ms.items(), key=lambda kv: -kv[1])[:4]
print("gpu timed: %.1f ms of passes in %.3f s wall; most:" % (total, s["wall_s"]), ", ".join("%s %.1f ms" % kv for kv in top))' \
    "$TMP/stats.json" "$CASE" || { echo "FAIL: gpu pass times"; exit 1; } ;;
esac
if [ "$CASE" = gpu_dam_break_dfsph ]; then
  # the solves ran on the GPU and were counted as the CPU counts them (at least the density
  # solve's two iterations a step, SPlisHSPlasH's minimum)
  python3 -c 'import json,sys
s=json.load(open(sys.argv[1]))
assert s["density_iterations_avg"] >= 2, "density_iterations_avg %s" % s["density_iterations_avg"]
assert s["density_error_avg"] <= 5e-4, "density_error_avg %s" % s["density_error_avg"]
print("solves ok:", {k: s[k] for k in ["density_iterations_avg","divergence_iterations_avg","density_error_avg"]})' \
    "$TMP/stats.json" || { echo "FAIL: dfsph solves"; exit 1; }
fi
