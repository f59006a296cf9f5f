#!/bin/sh
# tf-server on a catalogue folder: SIGHUP reloads it (a pack added to the folder is served), the
# server keeps running, and a SIGHUP that finds a broken pack changes nothing.
set -u
server=$1
tf_pack=$2
grid=$3
work=$(mktemp -d)
log="$work/log"
fail() { echo "sighup_reloads: $*" >&2; cat "$log"; kill "$pid" 2>/dev/null; rm -rf "$work"; exit 1; }
"$tf_pack" build "$grid" -o "$work/packs/one" >/dev/null || { echo "tf-pack build failed" >&2; exit 1; }
"$server" --listen 127.0.0.1:0 --metrics-listen off --catalogue "$work/packs" >"$log" 2>&1 &
pid=$!
wait_for() {
  for _ in $(seq 100); do
    grep -q "$1" "$log" && return 0
    sleep 0.1
  done
  return 1
}
wait_for 'serving terrain.v1.TerrainService' || fail "the server did not start"
"$tf_pack" build "$grid" -o "$work/packs/two" >/dev/null || fail "the second tf-pack build failed"
kill -HUP "$pid"
wait_for 'reloaded in .* generation 2, added two, removed -, replaced -, unchanged one' ||
  fail "SIGHUP did not reload the catalogue"
printf 'broken' >"$work/packs/two/manifest.tfp"
kill -HUP "$pid"
wait_for 'reload failed, still serving generation 2: dataset two' ||
  fail "a broken pack did not fail the reload"
kill -0 "$pid" 2>/dev/null || fail "the server died"
kill -TERM "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 0 ] || fail "tf-server exited with $rc after SIGTERM"
rm -rf "$work"
