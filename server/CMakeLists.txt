# terrain_server: terrain.v1.TerrainService (and TerrainAdmin, grpc.health.v1) over gRPC;
# tf-server: the command.
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(absl CONFIG REQUIRED)  # gRPC's own: its mutexes' settings
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # the HTTP API
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)  # --edit-feed (Redis streams)
# Off: tf-server reads packs and ESRI ASCII grids only, without GDAL (the container image, whose
# packs tf-pack builds); --terrain of any other input then says so.
option(TERRAIN_SERVER_READERS "tf-server prepares any tf-pack input at start (links GDAL)" ON)

add_library(terrain_server
  accept_guard.cpp
  admin_service.cpp
  auth.cpp
  body_answers.cpp
  call_pollers.cpp
  catalogue.cpp
  client_accounts.cpp
  cpu_pinning.cpp
  edit_feed.cpp
  edit_log.cpp
  elevation_api.cpp
  follow_call.cpp
  follow_stream.cpp
  frames.cpp
  ground_columns.cpp
  handlers.cpp
  health_service.cpp
  housekeeper.cpp
  http_api.cpp
  info_metrics.cpp
  metrics.cpp
  polled_call.cpp
  polled_terrain_calls.cpp
  process_metrics.cpp
  reloader.cpp
  served_terrain.cpp
  server.cpp
  server_config.cpp
  status_mapping.cpp
  terrain_edits.cpp
  terrain_service.cpp
  transport.cpp
  unary_call.cpp
)
add_library(terrain::server ALIAS terrain_server)
target_include_directories(terrain_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terrain_server
  PUBLIC terrain_proto terrain_health_proto terrain::core terrain::geo terrain::pack spdlog::spdlog prometheus-cpp::core
  PRIVATE terrain::baseline gRPC::grpc++_reflection prometheus-cpp::pull absl::status
          OpenSSL::SSL OpenSSL::Crypto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json PkgConfig::XXHASH PkgConfig::HIREDIS ${CMAKE_DL_LIBS} terrain::warnings)
if(TERRAIN_SERVER_READERS)
  target_link_libraries(terrain_server PRIVATE terrain::prepare)
  target_compile_definitions(terrain_server PRIVATE TERRAIN_SERVER_READERS=1)
else()
  target_compile_definitions(terrain_server PRIVATE TERRAIN_SERVER_READERS=0)
endif()
# What terrain_build_info says.
target_compile_definitions(terrain_server PRIVATE
  TERRAIN_VERSION="${PROJECT_VERSION}" TERRAIN_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
# The bundled default terrain, served when neither --pack nor --terrain is given.
target_compile_definitions(terrain_server PRIVATE
  TERRAIN_DEFAULT_GRID="${PROJECT_SOURCE_DIR}/data/default_terrain.asc")

add_executable(tf-server main.cpp server_options.cpp)
target_link_libraries(tf-server PRIVATE terrain_server terrain::baseline CLI11::CLI11 absl::synchronization
                      terrain::warnings)
