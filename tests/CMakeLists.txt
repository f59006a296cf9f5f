include(GoogleTest)

# Helpers shared by the test executables: meshes, walks, the brute-force oracle, GDAL reading.
add_library(terrain_testing STATIC testing/test_meshes.cpp testing/gdal_grid.cpp)
target_include_directories(terrain_testing PUBLIC testing)
target_link_libraries(terrain_testing PUBLIC terrain::core GTest::gtest GDAL::GDAL
                      PRIVATE terrain::warnings)
# The shared real data beside the checkout (../shared/data/terrain).
get_filename_component(TERRAIN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data/terrain" ABSOLUTE)
target_compile_definitions(terrain_testing PUBLIC
  TERRAIN_SHARED_DATA="${TERRAIN_SHARED_DATA}"
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

add_executable(core_tests
  core/height_grid_test.cpp
  core/locate_test.cpp
  core/mesh_builder_test.cpp
  core/neighbors_test.cpp
  core/oracle_property_test.cpp
  core/stride_test.cpp
  core/surface_test.cpp
)
target_link_libraries(core_tests PRIVATE terrain_testing GTest::gtest_main terrain::warnings)
# Same results across compilers and architectures (earcut's practice).
target_compile_options(core_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

add_executable(baseline_tests baseline/baseline_test.cpp)
target_link_libraries(baseline_tests PRIVATE terrain_testing terrain::baseline GTest::gtest_main
                      terrain::warnings)
target_compile_options(baseline_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(baseline_tests DISCOVERY_TIMEOUT 60)

# The quick start's main job runs and fails cleanly on bad input.
add_test(NAME demo.runs_on_the_bundled_terrain COMMAND tf-demo --quiet --entities 16 --steps 50)
add_test(NAME demo.rejects_unknown_arguments COMMAND tf-demo --bogus)
set_tests_properties(demo.rejects_unknown_arguments PROPERTIES WILL_FAIL TRUE)
add_test(NAME demo.reports_a_missing_terrain COMMAND tf-demo --terrain missing.asc)
set_tests_properties(demo.reports_a_missing_terrain PROPERTIES WILL_FAIL TRUE)

# tf-bench --quick: output parses, every locator reports, no mismatch (no timings checked).
add_test(NAME bench.quick_run_parses_and_agrees_with_the_oracle
         COMMAND ${CMAKE_COMMAND} -DTF_BENCH=$<TARGET_FILE:tf-bench>
                 -P ${PROJECT_SOURCE_DIR}/bench/check_quick_run.cmake)

add_subdirectory(loader)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(loadtest)
add_subdirectory(python)
