find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file, so that a file's build stays its own; each case is registered
# with CTest by gtest_discover_tests (label "unit").
file(GLOB GISFLUID_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
foreach(test_src ${GISFLUID_UNIT_TESTS})
  get_filename_component(test_name ${test_src} NAME_WE)
  add_executable(${test_name} ${test_src})
  target_link_libraries(${test_name} PRIVATE gisfluid_io gisfluid_core GTest::gtest_main gisfluid_warnings)
  target_compile_definitions(${test_name} PRIVATE
    GISFLUID_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    GISFLUID_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${test_name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endforeach()

# The GPU path's compute passes against the CPU (label "gpu"). They run for real on Mesa's
# llvmpipe through OSMesa where there is no GPU; LP_NUM_THREADS keeps llvmpipe to 2 threads, so
# they share a small machine's cores with the rest of the suite.
file(GLOB GISFLUID_GPU_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/*.cpp)
foreach(test_src ${GISFLUID_GPU_TESTS})
  get_filename_component(test_name ${test_src} NAME_WE)
  add_executable(${test_name} ${test_src})
  # OSMesa and EGL too: a test makes the viewer's kinds of context to share objects with
  target_link_libraries(${test_name} PRIVATE gisfluid_gpu gisfluid_core ${GISFLUID_OSMESA_LIBRARY}
                        ${GISFLUID_EGL_LIBRARY} GTest::gtest_main gisfluid_warnings)
  gtest_discover_tests(${test_name} PROPERTIES LABELS gpu ENVIRONMENT LP_NUM_THREADS=2 DISCOVERY_TIMEOUT 60)
endforeach()

# Every shader the program compiles, checked by Khronos' reference front end (glslangValidator)
# as well as by the driver that runs it: the compute passes as ComputeProgram assembles them
# (gisfluid-shader-source prints that text without a GL context), the viewer's drawing shaders
# as they are on disk (label "gpu;unit": it needs no context and takes seconds).
add_executable(gisfluid-shader-source ${CMAKE_CURRENT_SOURCE_DIR}/tools/ShaderSource.cpp)
target_link_libraries(gisfluid-shader-source PRIVATE gisfluid_gpu gisfluid_warnings)
add_test(NAME gpu.shaders_glslang
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gpu/glslang_shaders.sh $<TARGET_FILE:gisfluid-shader-source>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/shaders_glslang)
set_tests_properties(gpu.shaders_glslang PROPERTIES LABELS "gpu;unit" TIMEOUT 120)

# Command-line tests: the built executable against bundled data and broken inputs. Each case of
# a script is its own CTest test (label "cli").
set(GISFLUID_BAD_INPUT_CASES
  missing_file empty_file truncated not_a_raster all_nodata multi_band no_georeference two_by_two
  one_by_five malformed_scene empty_scene unknown_key wrong_type out_of_range nan_value
  unknown_method scene_dem_missing source_outside source_in_terrain source_syntax
  source_negative_q bad_frames unknown_option no_input stats_unwritable dfsph_paper_lists
  manning_missing manning_out_of_range manning_on_synthetic manning_class_codes
  imagery_missing imagery_not_a_raster imagery_no_georef imagery_fifo imagery_no_overlap imagery_is_an_output
  imagery_on_synthetic
  unknown_device gpu_paper gpu_click_headless)
foreach(case ${GISFLUID_BAD_INPUT_CASES})
  add_test(NAME cli.bad_input.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh ${case} $<TARGET_FILE:gisfluid>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli.bad_input.${case} PROPERTIES LABELS cli TIMEOUT 150)
endforeach()
set(GISFLUID_HEADLESS_CASES
  geographic_dem_300_frames utm_scene wgs84_scene volcano_scene ascii_grid_bare paper_method seconds
  dfsph_method wcsph_method quiet_bare_dem manning_raster gpu_dam_break gpu_dam_break_dfsph gpu_source)
foreach(case ${GISFLUID_HEADLESS_CASES})
  add_test(NAME cli.headless.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/headless_runs.sh ${case} $<TARGET_FILE:gisfluid>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli.headless.${case} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()

# The Jacksboro release on both devices: particle count, volume, wetted area (label "gpu").
add_test(NAME gpu.jacksboro
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gpu_jacksboro.sh $<TARGET_FILE:gisfluid> ${CMAKE_SOURCE_DIR})
set_tests_properties(gpu.jacksboro PROPERTIES LABELS "gpu;cli" TIMEOUT 900)
add_test(NAME gpu.jacksboro_dfsph
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gpu_jacksboro.sh $<TARGET_FILE:gisfluid> ${CMAKE_SOURCE_DIR} dfsph)
set_tests_properties(gpu.jacksboro_dfsph PROPERTIES LABELS "gpu;cli" TIMEOUT 900)

# The fuzzers' corpora replayed (tests/fuzz/fuzz_scene.cpp, fuzz_dem.cpp, fuzz_hydrograph.cpp, fuzz_raster.cpp,
# fuzz_layer.cpp; scripts/fuzz.sh
# explores with libFuzzer): every input refused with an InputError or run within the stats'
# contract, never another exception or a crash (label "unit;safety": the sanitizer build replays
# them too).
foreach(harness scene dem hydrograph raster layer)
  add_executable(fuzz_${harness}_replay fuzz/fuzz_${harness}.cpp)
  target_link_libraries(fuzz_${harness}_replay PRIVATE gisfluid_io gisfluid_core gisfluid_warnings)
  target_compile_definitions(fuzz_${harness}_replay PRIVATE GISFLUID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME fuzz.${harness}_corpus
           COMMAND fuzz_${harness}_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${harness}_corpus)
  set_tests_properties(fuzz.${harness}_corpus PROPERTIES LABELS "unit;safety" TIMEOUT 300)
endforeach()

# Nothing lost (issue 18): outputs never touch an input, special files are never replaced, inputs
# that are not files are refused at once, Ctrl-C / SIGTERM keep the results (label "cli"; the
# "safety" label marks the cases the sanitizer build runs too).
set(GISFLUID_NOTHING_LOST_CASES
  max_depth_is_dem max_depth_alias_dem max_depth_symlink_dem max_depth_hardlink_dem stats_is_scene
  stats_on_dem max_speed_is_manning screenshot_is_dem_png timeseries_is_hydrograph stats_device
  timeseries_fifo raster_folder two_rasters_alias particles_mesh_same every_numbered_clash
  stats_wrong_extension screenshot_jpg stats_empty max_depth_empty screenshot_empty screenshot_proc
  dem_fifo bare_dem_fifo scene_fifo hydrograph_zero_device hydrograph_folder deep_scene huge_scene
  seconds_nan seconds_huge time_seconds_huge wet_depth_nan rest_density_huge max_dt_huge radius_tiny dem_pixel_tiny dem_pixel_huge
  full_disk full_disk_mid_file
  sigint_mid_run sigterm_mid_run sigint_twice sigkill_checkpoint)
foreach(case ${GISFLUID_NOTHING_LOST_CASES})
  add_test(NAME cli.nothing_lost.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/nothing_lost.sh ${case} $<TARGET_FILE:gisfluid>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli.nothing_lost.${case} PROPERTIES LABELS "cli;safety" TIMEOUT 200)
endforeach()

# The quick validation subset with its asserted accuracy bounds (label "validation").
if(TARGET gisfluid-validate)
  add_test(NAME validation.quick
           COMMAND gisfluid-validate --quick --check --out ${CMAKE_BINARY_DIR}/validation-quick)
  set_tests_properties(validation.quick PROPERTIES LABELS validation TIMEOUT 300)
  # The dam break in a slab periodic across its thickness (no side walls: ghost particles,
  # docs/validation.md), held to the same bounds at a/2r = 16 and 24 (at 10 the two methods'
  # periodic fronts are 2.9 points apart, at the edge of the pair's 3-point bound).
  add_test(NAME validation.dam_periodic
           COMMAND gisfluid-validate --quick --check --cases dam_break --methods dfsph wcsph --dam-across 16 24
                   --dam-slab periodic --out ${CMAKE_BINARY_DIR}/validation-dam-periodic)
  set_tests_properties(validation.dam_periodic PROPERTIES LABELS validation TIMEOUT 600)
  # The same quick cases with their steps on the gpu device (llvmpipe here), held to the same
  # bounds as the cpu device's (issue 22): hydrostatic, the dam break and its pair and
  # self-convergence bounds, the volume balance.
  add_test(NAME validation.gpu_quick
           COMMAND gisfluid-validate --quick --check --device gpu --methods wcsph
                   --out ${CMAKE_BINARY_DIR}/validation-gpu-quick)
  set_tests_properties(validation.gpu_quick PROPERTIES LABELS "validation;gpu" TIMEOUT 600
                       ENVIRONMENT LP_NUM_THREADS=2)
  # dfsph's (GpuDfsph), the same cases and bounds: 47 s on llvmpipe
  add_test(NAME validation.gpu_quick_dfsph
           COMMAND gisfluid-validate --quick --check --device gpu --methods dfsph
                   --out ${CMAKE_BINARY_DIR}/validation-gpu-quick-dfsph)
  set_tests_properties(validation.gpu_quick_dfsph PROPERTIES LABELS "validation;gpu" TIMEOUT 600
                       ENVIRONMENT LP_NUM_THREADS=2)
endif()

# The fast rows of the stability matrix (docs/stability.md): no NaN, nothing below the terrain.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_FOUND)
  add_test(NAME validation.stability_fast
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/validation/stability.py $<TARGET_FILE:gisfluid> --fast)
  set_tests_properties(validation.stability_fast PROPERTIES LABELS validation TIMEOUT 300)
endif()

# Defaults that show the water: the radius rule on a real DEM, --source with --set (label "cli").
set(GISFLUID_DEFAULTS_CASES small_source_shows source_composes_with_set faint_source_note)
foreach(case ${GISFLUID_DEFAULTS_CASES})
  add_test(NAME cli.defaults.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/defaults.sh ${case} $<TARGET_FILE:gisfluid> ${CMAKE_SOURCE_DIR})
  set_tests_properties(cli.defaults.${case} PROPERTIES LABELS cli TIMEOUT 200)
endforeach()

# Render tests (label "render"): the viewer's scene graph (a gtest linking gisfluid_viewer) and
# real images, off-screen through OSMesa and in a real window under Xvfb (tests/render/).
add_executable(test_viewer_nodes ${CMAKE_CURRENT_SOURCE_DIR}/render/test_viewer_nodes.cpp)
target_link_libraries(test_viewer_nodes PRIVATE gisfluid_viewer gisfluid_io gisfluid_core GTest::gtest_main
                      gisfluid_warnings)
gtest_discover_tests(test_viewer_nodes TEST_PREFIX render. PROPERTIES LABELS render DISCOVERY_TIMEOUT 60)
# The off-screen context's EGL backend against its OSMesa one: the same scene, the same pixels
# (label "gpu" too: the EGL device's context, as a GPU run with images uses).
add_executable(test_offscreen_context ${CMAKE_CURRENT_SOURCE_DIR}/render/test_offscreen_context.cpp)
target_link_libraries(test_offscreen_context PRIVATE gisfluid_viewer gisfluid_io gisfluid_core GTest::gtest_main
                      gisfluid_warnings)
gtest_discover_tests(test_offscreen_context TEST_PREFIX render. PROPERTIES LABELS "render;gpu"
                     ENVIRONMENT LP_NUM_THREADS=2 DISCOVERY_TIMEOUT 60)
set(GISFLUID_RENDER_CASES not_blank source_differs view_sources gauge_flags click bad_options xvfb_window roughness_colours window_interrupt
    window_live window_wheel_zoom window_default_water sea_level big_dem_window hud_map_aids record_frames
    tank_view record_bad_folder video_mp4 video_interrupt video_bad_paths window_record window_record_pace imagery window_save window_save_readonly window_click_discharge
    footprint window_footprint)
foreach(case ${GISFLUID_RENDER_CASES})
  add_test(NAME render.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh ${case} $<TARGET_FILE:gisfluid>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(render.${case} PROPERTIES LABELS render TIMEOUT 120)
endforeach()
# The GPU solver's water drawn from its buffers (label "gpu" too: it runs the compute passes).
foreach(case gpu_particles_screenshot gpu_surface_screenshot gpu_speed_colours gpu_terrain_surface_screenshot
         gpu_source_framed gpu_recording gpu_egl_screenshot gpu_egl_gl_forwarding gpu_aniso_thin_flow)
  add_test(NAME render.${case}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh ${case} $<TARGET_FILE:gisfluid>
                   ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(render.${case} PROPERTIES LABELS "render;gpu" TIMEOUT 200 ENVIRONMENT LP_NUM_THREADS=2)
endforeach()
# The GPU run in a real window under Xvfb (its GLX context on the window's share list).
add_test(NAME render.gpu_window
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh gpu_window $<TARGET_FILE:gisfluid>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(render.gpu_window PROPERTIES LABELS "render;gpu" TIMEOUT 240 ENVIRONMENT LP_NUM_THREADS=2
                     PROCESSORS 2)
add_test(NAME render.gpu_window_record
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh gpu_window_record $<TARGET_FILE:gisfluid>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(render.gpu_window_record PROPERTIES LABELS "render;gpu" TIMEOUT 240 ENVIRONMENT LP_NUM_THREADS=2
                     PROCESSORS 2)
# OSG's GL calls through a forwarding table, forced (GISFLUID_GL_FORWARD=1), in the window and
# the GPU window under Xvfb: the same images as without it (GlDispatch.h).
add_test(NAME render.window_gl_forwarding
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh window_gl_forwarding $<TARGET_FILE:gisfluid>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(render.window_gl_forwarding PROPERTIES LABELS render TIMEOUT 120 PROCESSORS 2)
add_test(NAME render.gpu_window_gl_forwarding
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/render/render_tests.sh gpu_window_gl_forwarding $<TARGET_FILE:gisfluid>
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(render.gpu_window_gl_forwarding PROPERTIES LABELS "render;gpu" TIMEOUT 240
                     ENVIRONMENT LP_NUM_THREADS=2 PROCESSORS 2)
set_tests_properties(render.xvfb_window render.window_interrupt render.window_live render.window_wheel_zoom
                     render.window_default_water render.big_dem_window render.window_record render.window_record_pace render.window_save
                     render.window_click_discharge render.window_save_readonly
                     PROPERTIES PROCESSORS 2)

# GIS outputs: rasters in the DEM's CRS, exports, region crop, lon/lat sources (label "cli").
set(GISFLUID_GIS_OUTPUT_CASES utm_rasters geographic_lonlat region_crop exports_every
    degrees_vs_metres bad_output_folder bad_output_extension region_outside lonlat_bad flood_extent sources_layer gauges)
foreach(case ${GISFLUID_GIS_OUTPUT_CASES})
  add_test(NAME cli.gis_outputs.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gis_outputs.sh
           ${case} $<TARGET_FILE:gisfluid> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli.gis_outputs.${case} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()
