# The Python client (client/python, package terrain_follow): installed with pip, offline, into a
# fresh venv in this build folder, then its unittest suite against real tf-server processes on
# loopback ports. Debian's interpreter on purpose (its python3-grpcio and python3-protobuf),
# whatever `python3` is first on PATH.
set(TERRAIN_PYTHON /usr/bin/python3 CACHE FILEPATH "Interpreter of the Python client (Debian's)")

# What the tests run: `ninja python_client_test_deps` builds it alone.
add_custom_target(python_client_test_deps ALL)
add_dependencies(python_client_test_deps tf-server tf-load)

# Each in its own folder (its own venv), so that ctest may run them side by side.
add_test(NAME python.client
         COMMAND ${CMAKE_COMMAND} -E env TEST_PATTERN=test_[cs]*.py
                 sh ${CMAKE_CURRENT_SOURCE_DIR}/run_python_tests.sh ${TERRAIN_PYTHON}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/client $<TARGET_FILE:tf-server>
                 -v)
set_tests_properties(python.client PROPERTIES TIMEOUT 120)
# tf-server as processes against hostile peers (raw sockets, h2 connections that never read,
# descriptor limits, signals): the hardening issue's network cases.
add_test(NAME server.hardening
         COMMAND ${CMAKE_COMMAND} -E env TEST_PATTERN=test_hardening.py
                 TF_LOAD=$<TARGET_FILE:tf-load>
                 sh ${CMAKE_CURRENT_SOURCE_DIR}/run_python_tests.sh ${TERRAIN_PYTHON}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hardening
                 $<TARGET_FILE:tf-server> -v)
set_tests_properties(server.hardening PROPERTIES TIMEOUT 300)
