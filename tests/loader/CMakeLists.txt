# Loader tests, one executable per part (each part's fragment adds its own).
include(${CMAKE_CURRENT_SOURCE_DIR}/readers_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/simplify_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/pack_tests.cmake)
