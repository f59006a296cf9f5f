# terrain_tools: what the commands (tf-client, tf-load, tf-bench, ...) share: CLI11 option
# groups and their translation into library options.
find_package(CLI11 CONFIG REQUIRED)

add_library(terrain_tools STATIC src/connection_options.cpp)
add_library(terrain::tools ALIAS terrain_tools)
target_include_directories(terrain_tools PUBLIC include)
target_link_libraries(terrain_tools PUBLIC terrain::client CLI11::CLI11 PRIVATE terrain::warnings)
