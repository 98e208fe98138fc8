# gisfluid-bench: Google Benchmark suite of issue 5 (neighbour search, solver step, surface,
# paper-style frame, thread scaling, memory, growth) and `--summary FILE.json`.
find_package(benchmark REQUIRED)

add_executable(gisfluid-bench ${CMAKE_CURRENT_SOURCE_DIR}/gisfluid_bench.cpp)
target_link_libraries(gisfluid-bench PRIVATE gisfluid_core benchmark::benchmark
                      nlohmann_json::nlohmann_json gisfluid_warnings gisfluid_tuning)
# Build against a core without the slot-order API (used once to measure the baseline).
option(GISFLUID_BENCH_BASELINE "gisfluid-bench: core without CountingSortGrid slot access" OFF)
# The real-time factor of the bundled Jacksboro flood needs the DEM reader and scene loader.
if(TARGET gisfluid_io AND NOT GISFLUID_BENCH_BASELINE)
  target_link_libraries(gisfluid-bench PRIVATE gisfluid_io)
  target_compile_definitions(gisfluid-bench PRIVATE GISFLUID_BENCH_HAVE_IO=1
                             GISFLUID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
elseif(GISFLUID_DEVICE_BENCH)
  # the scene loader without GDAL: the DEM comes as --flood-terrain FILE (written by the full
  # build's --write-flood-terrain); the scene's path is relative to the working directory
  target_link_libraries(gisfluid-bench PRIVATE gisfluid_scene)
  target_compile_definitions(gisfluid-bench PRIVATE GISFLUID_BENCH_HAVE_IO=1 GISFLUID_BENCH_TERRAIN_FILE_ONLY=1
                             GISFLUID_SOURCE_DIR=".")
endif()
# The GPU path's passes (--gpu-summary).
if(TARGET gisfluid_gpu AND NOT GISFLUID_BENCH_BASELINE)
  target_link_libraries(gisfluid-bench PRIVATE gisfluid_gpu)
  target_compile_definitions(gisfluid-bench PRIVATE GISFLUID_BENCH_HAVE_GPU=1)
endif()
if(GISFLUID_BENCH_BASELINE)
  target_compile_definitions(gisfluid-bench PRIVATE GISFLUID_BENCH_BASELINE=1)
endif()

# One tiny smoke run (never asserts a time): the binary starts, builds a grid, visits pairs.
if(GISFLUID_BUILD_TESTS)
  enable_testing()  # the top CMakeLists may add this folder before its own enable_testing()
  add_test(NAME bench.smoke
           COMMAND gisfluid-bench --benchmark_filter=^neighbors/grid/n:2000/threads:1/
                   --benchmark_min_time=0.01)
  set_tests_properties(bench.smoke PROPERTIES LABELS bench TIMEOUT 20)
  # The flood's DEM as the terrain file a build without GDAL reads (bench/device_bundle.sh):
  # written, read back bit for bit; a cut file is refused by name with exit code 2.
  if(TARGET gisfluid_io)
    add_test(NAME bench.flood_terrain
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/flood_terrain_test.sh $<TARGET_FILE:gisfluid-bench>
                     ${CMAKE_BINARY_DIR}/bench_flood_terrain)
    set_tests_properties(bench.flood_terrain PROPERTIES LABELS "bench;gpu" TIMEOUT 90 ENVIRONMENT LP_NUM_THREADS=2)
  endif()
  # The GPU summary on 2000 particles (llvmpipe here): it runs and writes its JSON.
  if(TARGET gisfluid_gpu)
    add_test(NAME bench.gpu_smoke
             COMMAND bash -c "\"$0\" --gpu-summary \"$1\" --gpu-sizes 2000 && grep -q realtime_factor_with_surface \"$1\" && grep -q wcsph_forces.comp \"$1\" && python3 \"$2\" \"$1\" --sections gpu_frame_ms,gpu_frame_state,cpu_frame_state,gpu_jacksboro_flood,gpu_jacksboro_flood_dfsph,gpu_wcsph_accelerations_ns_per_particle,gpu_dfsph_frame_ms,gpu_dfsph_frame_state,cpu_dfsph_frame_state,gpu_reorder_step_ms,gpu_reorder_state,gpu_pass_profiles"
                     $<TARGET_FILE:gisfluid-bench> ${CMAKE_BINARY_DIR}/bench_gpu_smoke.json
                     ${CMAKE_CURRENT_SOURCE_DIR}/gpu_summary_check.py)
    set_tests_properties(bench.gpu_smoke PROPERTIES LABELS "bench;gpu" ENVIRONMENT LP_NUM_THREADS=2 TIMEOUT 60)
  endif()
endif()
