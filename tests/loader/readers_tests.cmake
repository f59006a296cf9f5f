# readers_tests: the loader's file readers on the shared real DEMs and LandXML TINs
# (TERRAIN_SHARED_DATA) and on small files each test writes into ::testing::TempDir().
add_executable(readers_tests
  ${CMAKE_CURRENT_LIST_DIR}/readers_test.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readers_test_hygiene.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readers_test_landxml.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readers_test_obj.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readers_test_ogr.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readers_test_ply.cpp
)
target_link_libraries(readers_tests PRIVATE terrain_testing terrain::loader GTest::gtest_main
                      terrain::warnings)
# A timeout, so that a reader that blocks (on a FIFO) fails instead of hanging the suite.
gtest_discover_tests(readers_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
