# Fuzz targets: each is one LLVMFuzzerTestOneInput over a module's input (fuzz/README.md).
# - TERRAIN_FUZZ=ON (clang; scripts/fuzz configures build-fuzz with clang++-14, ASan and UBSan):
#   NAME_fuzz, linked with libFuzzer, for fuzzing.
# - Always with the tests: NAME_replay, the same target with a plain main() that runs given
#   files once; the suite replays each committed corpus (fuzz/corpus/NAME) with it.
find_package(GDAL CONFIG REQUIRED)  # grid_readers makes in-memory GDAL files

function(terrain_fuzz_target name)
  cmake_parse_arguments(FUZZ "" "" "SOURCES;LIBRARIES;DEFINITIONS" ${ARGN})
  if(TERRAIN_FUZZ)
    add_executable(${name}_fuzz ${FUZZ_SOURCES})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name}_fuzz PRIVATE ${FUZZ_LIBRARIES} terrain::warnings)
    target_compile_definitions(${name}_fuzz PRIVATE ${FUZZ_DEFINITIONS})
  endif()
  if(TERRAIN_BUILD_TESTS)
    add_executable(${name}_replay ${FUZZ_SOURCES} replay_main.cpp)
    target_link_libraries(${name}_replay PRIVATE ${FUZZ_LIBRARIES} terrain::warnings)
    target_compile_definitions(${name}_replay PRIVATE ${FUZZ_DEFINITIONS})
    add_test(NAME fuzz.${name}_corpus_replays
             COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz.${name}_corpus_replays PROPERTIES
                         PASS_REGULAR_EXPRESSION "replayed [1-9][0-9]* inputs" TIMEOUT 300)
  endif()
endfunction()

terrain_fuzz_target(server_requests
  SOURCES server_requests_fuzz.cpp
  LIBRARIES terrain_server
  DEFINITIONS TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

add_library(terrain_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(terrain_fuzz_support PRIVATE terrain::warnings)

terrain_fuzz_target(tin_readers
  SOURCES tin_readers_fuzz.cpp
  LIBRARIES terrain_loader terrain_fuzz_support)
terrain_fuzz_target(grid_readers
  SOURCES grid_readers_fuzz.cpp
  LIBRARIES terrain_loader terrain_fuzz_support GDAL::GDAL)
terrain_fuzz_target(pack
  SOURCES pack_fuzz.cpp
  LIBRARIES terrain_pack terrain_fuzz_support)
# The pack's internal format (pack_format.h), as its own tests use it.
foreach(target IN ITEMS pack_fuzz pack_replay)
  if(TARGET ${target})
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/loader/pack/src)
  endif()
endforeach()
# GDAL's registration (loader/readers/src/gdal_support.h), so that the target can trim drivers.
foreach(target IN ITEMS grid_readers_fuzz grid_readers_replay)
  if(TARGET ${target})
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/loader/readers/src)
  endif()
endforeach()
