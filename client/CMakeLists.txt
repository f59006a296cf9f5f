# terrain_client: the C++ client library (TerrainClient for the unary calls and health, Follower
# for terrain following that survives server restarts), installed as the CMake package
# terrain_client (find_package(terrain_client CONFIG), target terrain::client); tf-client: the
# command. Uses terrain_proto and gRPC only, never the core or the server.
find_package(CLI11 CONFIG REQUIRED)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(terrain_client
  src/channel.cpp
  src/client_error.cpp
  src/follower.cpp
  src/result_queue.cpp
  src/retry_policy.cpp
  src/terrain_client.cpp
)
add_library(terrain::client ALIAS terrain_client)
set_target_properties(terrain_client PROPERTIES EXPORT_NAME client)
target_include_directories(terrain_client PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
  "$<INSTALL_INTERFACE:include>")
target_link_libraries(terrain_client
  PUBLIC terrain_proto gRPC::grpc++
  PRIVATE terrain_health_proto $<BUILD_INTERFACE:terrain::warnings>)

add_executable(tf-client
  tf_client/main.cpp
  tf_client/commands.cpp
  tf_client/follow_command.cpp
  tf_client/input.cpp
  tf_client/output.cpp
)
find_package(nlohmann_json CONFIG REQUIRED)
target_link_libraries(tf-client PRIVATE terrain_client terrain::tools_connection terrain::tools CLI11::CLI11
                      nlohmann_json::nlohmann_json terrain::warnings)

# The package: terrain_proto's and terrain_health_proto's rules are in proto/CMakeLists.txt, in
# the same export set.
install(TARGETS terrain_client EXPORT terrain_clientTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS tf-client RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(TERRAIN_CLIENT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/terrain_client)
install(EXPORT terrain_clientTargets NAMESPACE terrain:: DESTINATION ${TERRAIN_CLIENT_CMAKE_DIR})
configure_package_config_file(terrain_clientConfig.cmake.in
  "${CMAKE_CURRENT_BINARY_DIR}/terrain_clientConfig.cmake"
  INSTALL_DESTINATION ${TERRAIN_CLIENT_CMAKE_DIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/terrain_clientConfigVersion.cmake"
  VERSION 0.1.0 COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/terrain_clientConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/terrain_clientConfigVersion.cmake"
        DESTINATION ${TERRAIN_CLIENT_CMAKE_DIR})
add_subdirectory(python)
