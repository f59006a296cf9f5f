cmake_minimum_required(VERSION 3.25)  # Debian bookworm's cmake
project(terrain_follow VERSION 0.25.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TERRAIN_BUILD_TESTS "Build the test suite" ON)
option(TERRAIN_WERROR "Treat warnings as errors" OFF)
option(TERRAIN_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TERRAIN_TSAN "Build with ThreadSanitizer" OFF)
option(TERRAIN_FUZZ "Build the libFuzzer targets (clang; implies ASan and UBSan)" OFF)

include(cmake/terrain_warnings.cmake)

add_subdirectory(core)
add_subdirectory(geo)
add_subdirectory(baseline)
add_subdirectory(loader)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(tools)
add_subdirectory(loadtest)
add_subdirectory(demo)
add_subdirectory(bench)

if(TERRAIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(GDAL CONFIG REQUIRED)  # tests read the real DEMs in ../shared/data/terrain
  add_subdirectory(tests)
endif()
if(TERRAIN_BUILD_TESTS OR TERRAIN_FUZZ)
  add_subdirectory(fuzz)  # after tests: enable_testing() first
endif()
