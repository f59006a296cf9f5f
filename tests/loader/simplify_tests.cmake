# simplify_tests: the greedy-insertion TIN simplifier on the shared real DEMs
# (TERRAIN_SHARED_DATA, read with GDAL) and on small generated grids.
add_executable(simplify_tests ${CMAKE_CURRENT_LIST_DIR}/simplify_test.cpp)
target_link_libraries(simplify_tests PRIVATE terrain_testing terrain::simplify GTest::gtest_main
                      terrain::warnings)
# Same results across compilers and architectures (as the other suites).
target_compile_options(simplify_tests PRIVATE -ffp-contract=off)
gtest_discover_tests(simplify_tests DISCOVERY_TIMEOUT 60)
