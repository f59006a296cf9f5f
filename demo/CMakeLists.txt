# tf-demo: walks entities over a terrain and prints the heights (the quick start's main job
# until the server exists).
add_executable(tf-demo tf_demo.cpp)
find_package(CLI11 CONFIG REQUIRED)
target_link_libraries(tf-demo PRIVATE terrain::core terrain::tools CLI11::CLI11 terrain::warnings)
target_compile_definitions(tf-demo PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")
