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
target_include_directories(terrain_proto SYSTEM PUBLIC "${TERRAIN_PROTO_OUT}")
target_link_libraries(terrain_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
