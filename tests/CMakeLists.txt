include(GoogleTest)

# Helpers shared by the test executables: meshes, walks, the brute-force oracle, GDAL reading.
add_library(terrain_testing STATIC testing/test_meshes.cpp testing/gdal_grid.cpp)
target_include_directories(terrain_testing PUBLIC testing)
target_link_libraries(terrain_testing PUBLIC terrain::core terrain::tools GTest::gtest GDAL::GDAL
                      PRIVATE terrain::warnings)
# The shared real data beside the checkout (../shared/data/terrain).
get_filename_component(TERRAIN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data/terrain" ABSOLUTE)
target_compile_definitions(terrain_testing PUBLIC
  TERRAIN_SHARED_DATA="${TERRAIN_SHARED_DATA}"
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

add_executable(core_tests
  core/body_test.cpp
  core/edit_test.cpp
  core/grid_layout_test.cpp
  core/height_grid_test.cpp
  core/locate_test.cpp
  core/mesh_builder_test.cpp
  core/neighbors_test.cpp
  core/oracle_property_test.cpp
  core/stride_test.cpp
  core/surface_test.cpp
  core/text_safety_test.cpp
)
target_link_libraries(core_tests PRIVATE terrain_testing GTest::gtest_main terrain::warnings)
# Same results across compilers and architectures (earcut's practice).
target_compile_options(core_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

# Frames and the ellipsoid's metric, checked against GDAL's own transformations.
add_executable(geo_tests geo/geo_test.cpp)
target_link_libraries(geo_tests PRIVATE terrain::geo GDAL::GDAL GTest::gtest_main terrain::warnings)
target_compile_definitions(geo_tests PRIVATE
  TERRAIN_DEFAULT_PRJ="${PROJECT_SOURCE_DIR}/data/default_terrain.prj")
gtest_discover_tests(geo_tests DISCOVERY_TIMEOUT 60)

add_executable(baseline_tests baseline/baseline_test.cpp)
target_link_libraries(baseline_tests PRIVATE terrain_testing terrain::baseline GTest::gtest_main
                      terrain::warnings)
target_compile_options(baseline_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(baseline_tests DISCOVERY_TIMEOUT 60)

# The quick start's main job runs and fails cleanly on bad input.
add_test(NAME demo.runs_on_the_bundled_terrain COMMAND tf-demo --quiet --entities 16 --steps 50)
add_test(NAME demo.rejects_unknown_arguments
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=argument was not expected: --bogus" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-demo> --bogus)
add_test(NAME demo.reports_a_missing_terrain
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=1 "-DMESSAGE=missing.asc: cannot open the file" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-demo> --terrain missing.asc)

# tf-bench --quick: output parses, every locator reports, no mismatch (no timings checked).
add_test(NAME bench.quick_run_parses_and_agrees_with_the_oracle
         COMMAND ${CMAKE_COMMAND} -DTF_BENCH=$<TARGET_FILE:tf-bench>
                 -P ${PROJECT_SOURCE_DIR}/bench/check_quick_run.cmake)
# tf-bench's arguments through CLI11: a bad one is a usage error (2) naming it.
add_test(NAME bench.rejects_a_bad_ratio
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=--ratios: takes positive numbers, not '0'" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-bench> --ratios 0.1,0)
add_test(NAME bench.rejects_an_unknown_locator
         COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DMESSAGE=--locators: nope not in" -P ${PROJECT_SOURCE_DIR}/tests/expect_failure.cmake -- $<TARGET_FILE:tf-bench> --locators nas,nope)
# tf-bench --dem: terrains cut, resampled and simplified from a real raster with nodata.
add_test(NAME bench.dem_terrains_from_a_real_raster
         COMMAND ${CMAKE_COMMAND} -DTF_BENCH=$<TARGET_FILE:tf-bench>
                 -DDEM=${TERRAIN_SHARED_DATA}/dem/terra_elev.tif
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bench_dem_run
                 -P ${PROJECT_SOURCE_DIR}/bench/check_dem_run.cmake)
# scripts/bench's report generator on a tiny run (Debian's Python and matplotlib): every section
# of docs/benchmarks.md and both plots, written into this build folder.
set(TERRAIN_BENCH_PYTHON /usr/bin/python3 CACHE FILEPATH "Interpreter of scripts/bench_report.py")
add_test(NAME bench.report_from_a_tiny_run
         COMMAND ${CMAKE_COMMAND} -DPYTHON=${TERRAIN_BENCH_PYTHON}
                 -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/bench_report.py -DBUILD_DIR=${CMAKE_BINARY_DIR}
                 -DDEM=${TERRAIN_SHARED_DATA}/dem/whiteboxR_DEM.tif
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/bench_report
                 -P ${PROJECT_SOURCE_DIR}/bench/check_report.cmake)
set_tests_properties(bench.dem_terrains_from_a_real_raster bench.report_from_a_tiny_run
                     PROPERTIES TIMEOUT 120)

add_subdirectory(loader)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(loadtest)
add_subdirectory(tools)
add_subdirectory(python)
