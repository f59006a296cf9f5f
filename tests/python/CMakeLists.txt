# The Python client (client/python, package terrain_follow): installed with pip, offline, into a
# fresh venv in this build folder, then its unittest suite against real tf-server processes on
# loopback ports. Debian's interpreter on purpose (its python3-grpcio and python3-protobuf),
# whatever `python3` is first on PATH.
set(TERRAIN_PYTHON /usr/bin/python3 CACHE FILEPATH "Interpreter of the Python client (Debian's)")

# What the test runs: `ninja python_client_test_deps` builds it alone.
add_custom_target(python_client_test_deps ALL)
add_dependencies(python_client_test_deps tf-server)

add_test(NAME python.client
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run_python_tests.sh ${TERRAIN_PYTHON}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR} $<TARGET_FILE:tf-server> -v)
set_tests_properties(python.client PROPERTIES TIMEOUT 120)
