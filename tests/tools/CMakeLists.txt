# terrain::tools: the shared walk and synthetic terrains.
add_executable(tools_tests tools_test.cpp)
target_link_libraries(tools_tests PRIVATE terrain::tools GTest::gtest_main terrain::warnings)
gtest_discover_tests(tools_tests DISCOVERY_TIMEOUT 60)
