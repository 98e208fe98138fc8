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

# Command-line tests: the built executable against bundled data and broken inputs.
file(GLOB GISFLUID_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(test_script ${GISFLUID_CLI_TESTS})
  get_filename_component(test_name ${test_script} NAME_WE)
  add_test(NAME cli.${test_name}
           COMMAND bash ${test_script} $<TARGET_FILE:gisfluid> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(cli.${test_name} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()
