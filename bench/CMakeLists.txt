# gisfluid-bench: Google Benchmark suite of issue 5 (neighbour search, solver step, surface,
# paper-style frame, thread scaling, memory, growth) and `--summary FILE.json`.
find_package(benchmark REQUIRED)

add_executable(gisfluid-bench ${CMAKE_CURRENT_SOURCE_DIR}/gisfluid_bench.cpp)
target_link_libraries(gisfluid-bench PRIVATE gisfluid_core benchmark::benchmark
                      nlohmann_json::nlohmann_json gisfluid_warnings gisfluid_tuning)
# Build against a core without the slot-order API (used once to measure the baseline).
option(GISFLUID_BENCH_BASELINE "gisfluid-bench: core without CountingSortGrid slot access" OFF)
if(GISFLUID_BENCH_BASELINE)
  target_compile_definitions(gisfluid-bench PRIVATE GISFLUID_BENCH_BASELINE=1)
endif()

# One tiny smoke run (never asserts a time): the binary starts, builds a grid, visits pairs.
if(GISFLUID_BUILD_TESTS)
  add_test(NAME bench.smoke
           COMMAND gisfluid-bench --benchmark_filter=^neighbors/grid/n:2000/threads:1$
                   --benchmark_min_time=0.01)
  set_tests_properties(bench.smoke PROPERTIES LABELS bench TIMEOUT 20)
endif()
