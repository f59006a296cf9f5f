# Loader tests, one executable per part (each part's fragment adds its own; a missing one fails
# the configure).
include(${CMAKE_CURRENT_SOURCE_DIR}/readers_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/simplify_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/pack_tests.cmake)
