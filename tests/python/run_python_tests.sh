#!/bin/sh
# The Python client's ctest: a fresh venv in the build folder (Debian's interpreter, with the
# system site packages for grpcio and protobuf), terrain_follow pip-installed into it offline
# from a clean copy of client/python and proto/ (as a fresh clone has them: no generated files
# carried over), then tests/python's unittest suite against real tf-server processes.
# Usage: run_python_tests.sh PYTHON SOURCE_DIR WORK_DIR TF_SERVER [unittest args...]
# TEST_PATTERN picks the test files (default test_*.py); TF_LOAD, when set, is passed on.
set -eu
python=$1 src=$2 work=$3 server=$4
shift 4
[ -x "$server" ] || { echo "run_python_tests: tf-server not built: $server" >&2; exit 1; }
[ -x "$python" ] || { echo "run_python_tests: no interpreter $python" >&2; exit 1; }

stage=$work/stage venv=$work/venv
rm -rf "$stage" "$venv"
mkdir -p "$stage/client"
cp -R "$src/client/python" "$stage/client/python"
cp -R "$src/proto" "$stage/proto"
rm -rf "$stage/client/python/build" "$stage/client/python/dist" \
       "$stage/client/python/terrain_follow/_proto" "$stage/client/python"/*.egg-info
find "$stage" -name __pycache__ -prune -exec rm -rf {} +

"$python" -m venv --system-site-packages "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-build-isolation \
  --no-deps --no-index "$stage/client/python"

# Not from the source tree: terrain_follow must come from the venv.
cd "$work"
export PYTHONDONTWRITEBYTECODE=1 TF_SERVER="$server" TERRAIN_SOURCE_DIR="$src"
"$venv/bin/python" -c 'import sys, terrain_follow; p = terrain_follow.__file__
sys.exit(0 if p.startswith(sys.prefix) else "terrain_follow imported from " + p)'
exec "$venv/bin/python" -m unittest discover -s "$src/tests/python" -p "${TEST_PATTERN:-test_*.py}" "$@"
