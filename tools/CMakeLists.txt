# terrain_tools: what commands, benchmarks and tests share without the network (the
# random-waypoint walk, synthetic grids and TINs); terrain_tools_connection: the commands' CLI11 option groups for a
# connection (TLS, client certificates, tokens) and their translation into client options.
find_package(CLI11 CONFIG REQUIRED)

add_library(terrain_tools STATIC src/random_waypoint.cpp src/synthetic_terrain.cpp)
add_library(terrain::tools ALIAS terrain_tools)
target_include_directories(terrain_tools PUBLIC include)
target_link_libraries(terrain_tools PUBLIC terrain::core PRIVATE terrain::warnings)

add_library(terrain_tools_connection STATIC src/connection_options.cpp)
add_library(terrain::tools_connection ALIAS terrain_tools_connection)
target_include_directories(terrain_tools_connection PUBLIC include)
target_link_libraries(terrain_tools_connection PUBLIC terrain::client CLI11::CLI11
                      PRIVATE terrain::warnings)
