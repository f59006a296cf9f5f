# tf-bench: the locate benchmark. Prints the paper's comparison tables (tests per query) and
# what they cost in time, for every locator on the same walks, over synthetic terrains or terrains
# cut, resampled and simplified from a real DEM (--dem: the loader's GDAL reader, its simplifier).
find_package(GDAL CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
add_executable(tf-bench tf_bench.cpp bench_options.cpp bench_terrains.cpp terrain_bench.cpp
               locator_pass.cpp synthetic_terrain.cpp dem_terrain.cpp)
target_link_libraries(tf-bench PRIVATE terrain::baseline terrain::loader terrain::simplify terrain::tools
                      GDAL::GDAL CLI11::CLI11 nlohmann_json::nlohmann_json terrain::warnings)
target_compile_definitions(tf-bench PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

# simplify-bench: the TIN simplifier's build time on a real million-sample raster (Google
# Benchmark).
find_package(benchmark CONFIG REQUIRED)
get_filename_component(TERRAIN_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data/terrain" ABSOLUTE)
add_executable(simplify-bench simplify_bench.cpp)
target_link_libraries(simplify-bench PRIVATE terrain::loader terrain::simplify benchmark::benchmark
                      terrain::warnings)
target_compile_definitions(simplify-bench PRIVATE TERRAIN_SHARED_DATA="${TERRAIN_SHARED_DATA}")

# body-bench: a body (four wheels, a disk) against a point, per update (Google Benchmark).
add_executable(body-bench body_bench.cpp)
target_link_libraries(body-bench PRIVATE terrain::core terrain::tools benchmark::benchmark
                      terrain::warnings)
target_compile_definitions(body-bench PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

# edit-bench: a live edit's cost from request to answer, logged and swapped in (Google Benchmark).
add_executable(edit-bench edit_bench.cpp)
target_link_libraries(edit-bench PRIVATE terrain_server terrain::prepare terrain::pack
                      benchmark::benchmark terrain::warnings)
target_compile_definitions(edit-bench PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc"
  TERRAIN_SHARED_DATA="${TERRAIN_SHARED_DATA}")

# server-bench: per-update cost of tf-server, in process (no gRPC) and over a loopback Follow
# stream with messages of 1, 100 and 1,000 updates.
add_executable(server-bench server_bench.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BENCH_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # (e): the HTTP API's client
target_link_libraries(server-bench PRIVATE terrain_server terrain_proto terrain::tools CLI11::CLI11 PkgConfig::BENCH_HTTPLIB
                      terrain::warnings)
target_compile_definitions(server-bench PRIVATE
  TERRAIN_BUILD_TYPE="$<CONFIG>"
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

# tf-query-bench: QueryHeights throughput from the C++ client against running servers, rows
# against packed columns, each beside the null service.
add_executable(tf-query-bench query_throughput.cpp)
target_link_libraries(tf-query-bench PRIVATE terrain::client CLI11::CLI11 nlohmann_json::nlohmann_json
                      terrain::warnings)

# tf-async-floor: a null Follow service on gRPC's completion-queue API alone, the floor of a
# single-update message's server CPU that tf-server's Follow threads are measured against.
add_executable(tf-async-floor async_floor.cpp)
target_link_libraries(tf-async-floor PRIVATE terrain_proto gRPC::grpc++_reflection CLI11::CLI11
                      terrain::warnings)
