cmake_minimum_required(VERSION 3.20)
project(gisfluid VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GISFLUID_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GISFLUID_NATIVE "Tune for this CPU (-march=native); off for a portable build" ON)
# gisfluid-bench's GPU summary alone, for a GPU machine that has a compiler and a GL driver but
# no GDAL, OpenSceneGraph, Mesa or X11 (bench/device_bundle.sh builds it here, and carries it
# there with the few libraries it needs): the core, the scene loader (no GDAL), the gpu library
# on EGL alone; the Jacksboro DEM comes as the terrain file `gisfluid-bench --write-flood-terrain`
# writes from the full build.
option(GISFLUID_DEVICE_BENCH "Build only gisfluid-bench for a GPU machine (EGL, no GDAL/OSG/Mesa/X11)" OFF)
if(GISFLUID_DEVICE_BENCH)
  set(GISFLUID_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(GISFLUID_BUILD_VALIDATION OFF CACHE BOOL "" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(NOT GISFLUID_DEVICE_BENCH)
  find_package(GDAL REQUIRED)
  find_package(CLI11 CONFIG QUIET)
endif()

# Warnings live in an interface target (as pbrt-v4's pbrt_warnings), not in global flags.
add_library(gisfluid_warnings INTERFACE)
target_compile_options(gisfluid_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

add_library(gisfluid_tuning INTERFACE)
if(GISFLUID_NATIVE)
  target_compile_options(gisfluid_tuning INTERFACE $<$<CONFIG:Release>:-march=native>)
endif()

# ---- core: physics, grid, surface. Eigen + OpenMP + std only (no OSG, no GDAL). ----
file(GLOB GISFLUID_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.cpp)
add_library(gisfluid_core STATIC ${GISFLUID_CORE_SOURCES})
target_include_directories(gisfluid_core PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(gisfluid_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
                      PRIVATE gisfluid_warnings gisfluid_tuning)
# The solver's slot loops take sqrt(r^2) and never read errno; GCC vectorises sqrt only without
# errno handling.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(gisfluid_core PRIVATE -fno-math-errno)
endif()

# ---- io: GDAL rasters, scene JSON, stats JSON, exporters. ----
file(GLOB GISFLUID_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/io/*.cpp)
if(GISFLUID_DEVICE_BENCH)
  # the scene loader and what it calls, none of which reads a raster
  set(GISFLUID_IO_SOURCES ${CMAKE_SOURCE_DIR}/src/io/SceneJson.cpp ${CMAKE_SOURCE_DIR}/src/io/Hydrograph.cpp
      ${CMAKE_SOURCE_DIR}/src/io/NumberList.cpp ${CMAKE_SOURCE_DIR}/src/io/FileGuard.cpp
      ${CMAKE_SOURCE_DIR}/src/io/MeshExport.cpp ${CMAKE_SOURCE_DIR}/src/io/OutputFile.cpp)
  add_library(gisfluid_scene STATIC ${GISFLUID_IO_SOURCES})
  target_include_directories(gisfluid_scene PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_link_libraries(gisfluid_scene PUBLIC gisfluid_core nlohmann_json::nlohmann_json
                        PRIVATE gisfluid_warnings gisfluid_tuning)
else()
add_library(gisfluid_io STATIC ${GISFLUID_IO_SOURCES})
target_include_directories(gisfluid_io PUBLIC ${CMAKE_SOURCE_DIR}/include)
if(TARGET GDAL::GDAL)
  set(GISFLUID_GDAL_TARGET GDAL::GDAL)
else()
  set(GISFLUID_GDAL_TARGET ${GDAL_LIBRARY})
  target_include_directories(gisfluid_io PRIVATE ${GDAL_INCLUDE_DIR})
endif()
target_link_libraries(gisfluid_io PUBLIC gisfluid_core nlohmann_json::nlohmann_json
                      PRIVATE ${GISFLUID_GDAL_TARGET} gisfluid_warnings gisfluid_tuning)
endif()

# ---- viewer: the OpenSceneGraph scene (terrain, water, picking, Hud), in a window or off-screen
# through OSMesa. -lOSMesa goes ahead of the OSG libraries so that an OSMesa context gets the GL
# entry points (shared/DESIGN.md, "Known to work here").
if(NOT GISFLUID_DEVICE_BENCH)
find_package(OpenSceneGraph REQUIRED COMPONENTS osgViewer osgGA osgUtil osgText osgDB)
find_package(X11 REQUIRED)
find_package(ZLIB REQUIRED)
find_library(GISFLUID_OSMESA_LIBRARY OSMesa REQUIRED)
# EGL: the off-screen context on a GPU device (OffscreenContext's Egl backend); libEGL exports
# no gl* symbols, so it does not come between OSG and libOSMesa's
find_library(GISFLUID_VIEWER_EGL_LIBRARY EGL REQUIRED)
file(GLOB GISFLUID_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/viewer/*.cpp)
add_library(gisfluid_viewer STATIC ${GISFLUID_VIEWER_SOURCES})
target_include_directories(gisfluid_viewer PUBLIC ${CMAKE_SOURCE_DIR}/include ${OPENSCENEGRAPH_INCLUDE_DIRS}
                           PRIVATE ${X11_INCLUDE_DIR})
target_compile_definitions(gisfluid_viewer PRIVATE GISFLUID_SHADER_DIR="${CMAKE_SOURCE_DIR}/shaders")
target_link_libraries(gisfluid_viewer PUBLIC gisfluid_io gisfluid_core ${GISFLUID_OSMESA_LIBRARY}
                      ${OPENSCENEGRAPH_LIBRARIES} ${GISFLUID_VIEWER_EGL_LIBRARY} ${X11_LIBRARIES} ZLIB::ZLIB
                      ${CMAKE_DL_LIBS}
                      PRIVATE gisfluid_warnings gisfluid_tuning)
endif()

# ---- gpu: the solver's passes as OpenGL 4.5 compute shaders on shader storage buffers. GL lives
# here only (core stays free of it). The context comes from EGL on a GPU device, else OSMesa
# (llvmpipe without a GPU); the GL 4.5 entry points are loaded through their GetProcAddress,
# since libOSMesa exports only GL 1.x symbols. The GLSL of shaders/gpu is compiled into the
# library (cmake/EmbedShaders.cmake).
# In a window the context is GLX, on the share list of the window's: glvnd's libGLX only (not
# libOpenGL, whose gl* symbols must not come ahead of libOSMesa's).
find_library(GISFLUID_EGL_LIBRARY EGL REQUIRED)
if(NOT GISFLUID_DEVICE_BENCH)
  set(OpenGL_GL_PREFERENCE GLVND)
  find_package(OpenGL REQUIRED COMPONENTS GLX)
endif()
file(GLOB GISFLUID_GPU_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/gpu/*.cpp)
file(GLOB GISFLUID_GPU_SHADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/gpu/*.glsl
     ${CMAKE_SOURCE_DIR}/shaders/gpu/*.comp)
set(GISFLUID_GPU_EMBEDDED ${CMAKE_BINARY_DIR}/generated/GpuShaderSources.cpp)
add_custom_command(OUTPUT ${GISFLUID_GPU_EMBEDDED}
                   COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_SOURCE_DIR}/shaders/gpu -DOUT=${GISFLUID_GPU_EMBEDDED}
                           -P ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
                   DEPENDS ${GISFLUID_GPU_SHADERS} ${CMAKE_SOURCE_DIR}/cmake/EmbedShaders.cmake
                   COMMENT "Embedding the GPU compute shaders")
add_library(gisfluid_gpu STATIC ${GISFLUID_GPU_SOURCES} ${GISFLUID_GPU_EMBEDDED})
target_include_directories(gisfluid_gpu PUBLIC ${CMAKE_SOURCE_DIR}/include)
if(GISFLUID_DEVICE_BENCH)
  target_compile_definitions(gisfluid_gpu PRIVATE GISFLUID_GPU_EGL_ONLY=1)
  target_link_libraries(gisfluid_gpu PUBLIC gisfluid_core PRIVATE ${GISFLUID_EGL_LIBRARY} gisfluid_warnings
                        gisfluid_tuning)
else()
target_include_directories(gisfluid_gpu PRIVATE ${X11_INCLUDE_DIR})
target_link_libraries(gisfluid_gpu PUBLIC gisfluid_core PRIVATE ${GISFLUID_OSMESA_LIBRARY} ${GISFLUID_EGL_LIBRARY}
                      ${OPENGL_glx_LIBRARY} ${X11_LIBRARIES} gisfluid_warnings gisfluid_tuning)
endif()

# ---- the command-line application ----
if(NOT GISFLUID_DEVICE_BENCH)
file(GLOB GISFLUID_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_executable(gisfluid ${GISFLUID_APP_SOURCES})
target_include_directories(gisfluid PRIVATE ${CMAKE_SOURCE_DIR}/src/app)
target_link_libraries(gisfluid PRIVATE gisfluid_viewer gisfluid_gpu gisfluid_io gisfluid_core gisfluid_warnings)
if(TARGET CLI11::CLI11)
  target_link_libraries(gisfluid PRIVATE CLI11::CLI11)
endif()
endif()


# Benchmarks (Google Benchmark) and the validation runner live in their own folders.
option(GISFLUID_BUILD_BENCH "Build gisfluid-bench (Google Benchmark)" ON)
option(GISFLUID_BUILD_VALIDATION "Build gisfluid-validate" ON)
foreach(sub bench validation)
  string(TOUPPER ${sub} SUB)
  if(GISFLUID_BUILD_${SUB} AND EXISTS ${CMAKE_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

if(GISFLUID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The libFuzzer harnesses of the scene, the DEM, the hydrograph and the rasters laid on a DEM (tests/fuzz/; clang only:
# scripts/fuzz.sh configures them). The same files' replays of their corpora are tests of every build (tests/).
option(GISFLUID_FUZZ "Build fuzz_scene, fuzz_dem, fuzz_hydrograph, fuzz_raster and fuzz_layer, the libFuzzer harnesses (clang, -fsanitize=fuzzer)" OFF)
if(GISFLUID_FUZZ)
  foreach(harness scene dem hydrograph raster layer)
    add_executable(fuzz_${harness} tests/fuzz/fuzz_${harness}.cpp)
    target_compile_definitions(fuzz_${harness} PRIVATE GISFLUID_LIBFUZZER GISFLUID_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    target_link_libraries(fuzz_${harness} PRIVATE gisfluid_io gisfluid_core gisfluid_warnings)
    target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
