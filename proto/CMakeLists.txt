# terrain_proto: the service contract (terrain/v1/terrain.proto) compiled to C++ messages and
# gRPC stubs. Generated code is not ours: it gets no warning flags and its include directory is
# SYSTEM, so including it from first-party code stays warning-free.
# GLOBAL: the server and the tests use these imported targets from other directories.
find_package(Protobuf REQUIRED GLOBAL)  # module mode: Debian ships no protobuf CMake config
find_package(gRPC CONFIG REQUIRED GLOBAL)

add_library(terrain_proto terrain/v1/terrain.proto)
add_library(terrain::proto ALIAS terrain_proto)
set(TERRAIN_PROTO_OUT "${CMAKE_CURRENT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${TERRAIN_PROTO_OUT}")
protobuf_generate(TARGET terrain_proto LANGUAGE cpp
                  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
                  PROTOC_OUT_DIR "${TERRAIN_PROTO_OUT}")
protobuf_generate(TARGET terrain_proto LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
                  PROTOC_OUT_DIR "${TERRAIN_PROTO_OUT}")
target_include_directories(terrain_proto SYSTEM PUBLIC "$<BUILD_INTERFACE:${TERRAIN_PROTO_OUT}>")
# Installed (imported) include directories are SYSTEM for their users anyway.
target_include_directories(terrain_proto PUBLIC "$<INSTALL_INTERFACE:include>")
target_link_libraries(terrain_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# Installed with the client package (client/CMakeLists.txt installs the export set): the library
# and the generated headers, as terrain::proto.
include(GNUInstallDirs)
set_target_properties(terrain_proto PROPERTIES EXPORT_NAME proto)
install(TARGETS terrain_proto EXPORT terrain_clientTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES "${TERRAIN_PROTO_OUT}/terrain/v1/terrain.pb.h"
              "${TERRAIN_PROTO_OUT}/terrain/v1/terrain.grpc.pb.h"
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/terrain/v1)

# grpc.health.v1, for terrain_client's Health() (Debian ships no health.proto): generated code as
# above. Private to terrain_client, and installed only because a static library's private
# dependencies travel with it.
add_library(terrain_health_proto STATIC grpc/health/v1/health.proto)
protobuf_generate(TARGET terrain_health_proto LANGUAGE cpp
                  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
                  PROTOC_OUT_DIR "${TERRAIN_PROTO_OUT}")
protobuf_generate(TARGET terrain_health_proto LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
                  PROTOC_OUT_DIR "${TERRAIN_PROTO_OUT}")
target_include_directories(terrain_health_proto SYSTEM
                           PUBLIC "$<BUILD_INTERFACE:${TERRAIN_PROTO_OUT}>")
target_link_libraries(terrain_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(terrain_health_proto PROPERTIES EXPORT_NAME health_proto)
install(TARGETS terrain_health_proto EXPORT terrain_clientTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
