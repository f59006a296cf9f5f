# Fuzz targets: each is one LLVMFuzzerTestOneInput over a module's input (fuzz/README.md).
# - TERRAIN_FUZZ=ON (clang; scripts/fuzz configures build-fuzz with clang++-14, ASan and UBSan):
#   NAME_fuzz, linked with libFuzzer, for fuzzing.
# - Always with the tests: NAME_replay, the same target with a plain main() that runs given
#   files once; the suite replays each committed corpus (fuzz/corpus/NAME) with it.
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
