# terrain_follow, the Python client, is built by pip (pyproject.toml; its build step runs protoc
# on ../../proto), not by CMake. This optional target pip-installs it, offline, into a venv in
# the build folder, to run the examples against a server:
#   ninja -C build terrain_follow_venv
#   build/client/python/venv/bin/python client/python/examples/follow_walk.py
# The tests (tests/python) make their own venv from a clean copy.
set(TERRAIN_PYTHON /usr/bin/python3 CACHE FILEPATH "Interpreter of the Python client (Debian's)")
set(TERRAIN_FOLLOW_VENV "${CMAKE_CURRENT_BINARY_DIR}/venv")
add_custom_target(terrain_follow_venv
  COMMAND ${TERRAIN_PYTHON} -m venv --system-site-packages "${TERRAIN_FOLLOW_VENV}"
  COMMAND "${TERRAIN_FOLLOW_VENV}/bin/python" -m pip install --quiet --disable-pip-version-check
          --no-build-isolation --no-deps --no-index --force-reinstall "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "Installing terrain_follow into ${TERRAIN_FOLLOW_VENV}"
  VERBATIM)
