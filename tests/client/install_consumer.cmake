# Installs the build tree BUILD_DIR into WORK_DIR/prefix, then configures, builds and runs the
# outside project CONSUMER_SOURCE against that prefix with find_package(terrain_client).
# cmake -DBUILD_DIR=... -DCONSUMER_SOURCE=... -DWORK_DIR=... [-DCXX_COMPILER=...]
#       [-DGENERATOR=...] [-DSANITIZER_FLAGS=-fsanitize=...] -P install_consumer.cmake
foreach(var BUILD_DIR CONSUMER_SOURCE WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "install_consumer.cmake: ${var} is not set")
  endif()
endforeach()

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${what}: ok")
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
run("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")

# The package holds the client's and the generated headers, the libraries and the config.
foreach(file include/terrain/client/follower.h include/terrain/client/terrain_client.h
             include/terrain/v1/terrain.pb.h include/terrain/v1/terrain.grpc.pb.h)
  if(NOT EXISTS "${prefix}/${file}")
    message(FATAL_ERROR "the installed package lacks ${file}")
  endif()
endforeach()
file(GLOB_RECURSE configs "${prefix}/*/terrain_clientConfig.cmake")
if(NOT configs)
  message(FATAL_ERROR "the installed package has no terrain_clientConfig.cmake")
endif()

set(args -S "${CONSUMER_SOURCE}" -B "${WORK_DIR}/build" "-DCMAKE_PREFIX_PATH=${prefix}"
    -DCMAKE_BUILD_TYPE=Release)
if(GENERATOR)
  list(APPEND args -G "${GENERATOR}")
endif()
if(CXX_COMPILER)
  list(APPEND args "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()
if(SANITIZER_FLAGS)
  list(APPEND args "-DCMAKE_CXX_FLAGS=${SANITIZER_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${SANITIZER_FLAGS}")
endif()
run("configure the consumer" ${CMAKE_COMMAND} ${args})
run("build the consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("run the consumer" "${WORK_DIR}/build/terrain_consumer")
if(NOT last_output MATCHES "terrain_consumer: ok")
  message(FATAL_ERROR "the consumer printed:\n${last_output}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
