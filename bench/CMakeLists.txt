# tf-bench: the locate benchmark. Prints the paper's comparison tables (tests per query) and
# what they cost in time, for every locator on the same walks.
add_executable(tf-bench tf_bench.cpp synthetic_terrain.cpp)
target_link_libraries(tf-bench PRIVATE terrain::baseline terrain::warnings)
target_compile_definitions(tf-bench PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")
