#!/bin/sh
# tf-client against a tf-server process on the bundled terrain: info, health, query (arguments,
# CSV file, stdin, frames, datasets), sample, follow --summary, reload and edit answer with exit 0
# and the expected output; bad
# input exits 2 with a one-line message. Usage: tf_client_cli.sh TF_SERVER TF_CLIENT
set -u
server=$1
client=$2
work=$(mktemp -d)
log=$work/server.log
mkdir "$work/edits"
"$server" --listen 127.0.0.1:0 --metrics-listen off --port-file "$work/port" \
  --edits-dir "$work/edits" >"$log" 2>&1 &
pid=$!
cleanup() {
  kill -TERM "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
for _ in $(seq 200); do
  [ -s "$work/port" ] && break
  sleep 0.1
done
port=$(cat "$work/port" 2>/dev/null)
[ -n "$port" ] || { cat "$log"; echo "tf-server did not start" >&2; exit 1; }
export TERRAIN_SERVER=127.0.0.1:$port

failures=0
fail() {
  echo "FAILED: $*" >&2
  failures=$((failures + 1))
}
# expect CODE PATTERN ARGS...: tf-client ARGS exits CODE and its output (stdout and stderr)
# matches the grep -E PATTERN.
expect() {
  code=$1
  pattern=$2
  shift 2
  "$client" "$@" >"$work/out" 2>&1
  rc=$?
  [ "$rc" -eq "$code" ] || fail "tf-client $* exited $rc, not $code: $(cat "$work/out")"
  grep -Eq -- "$pattern" "$work/out" || fail "tf-client $* printed no match for '$pattern':
$(cat "$work/out")"
}

# The bundled terrain: x 664737 .. 685977, y 4878949 .. 4895779.
expect 0 'locator +nas' info
expect 0 '"max_batch_updates":10000' --json info
expect 0 '^SERVING$' health
expect 0 '"status":"SERVING"' health --service terrain.v1.TerrainService --json
expect 1 'NOT_FOUND' health --service no.such.Service
expect 0 '^670000 +4880000 +OK +[0-9.]+ +[0-9]+' query 670000 4880000 680000 4890000
expect 0 '^ +0 +0 +OUTSIDE' query 670000 4880000 0 0
expect 0 '"status":"OK","height":[0-9.]+,"triangle":[0-9]+' --json query 670000 4880000
printf 'x,y\n670000,4880000\n680000 4890000\n\n# comment\n675000, 4885000\n' >"$work/points.csv"
expect 0 '^675000 +4885000 +OK' query --csv "$work/points.csv"
[ "$(grep -c OK "$work/out")" -eq 3 ] || fail "query --csv: not 3 OK rows: $(cat "$work/out")"
printf '670000 4880000\n' | "$client" query --csv - >"$work/out" 2>&1 || fail "query --csv - failed"
grep -q '^670000 *4880000 *OK' "$work/out" || fail "query --csv -: $(cat "$work/out")"
printf '670000 4880000\n' | "$client" --json query - >"$work/out" 2>&1 || fail "query - failed"
grep -q '"x":670000,"y":4880000,"status":"OK"' "$work/out" || fail "query -: $(cat "$work/out")"
expect 0 'length 300.000, 4 samples' sample 670000 4880000 670300 4880000 --spacing 100
expect 0 '"distance":300,' --json sample 670000 4880000 670300 4880000 --spacing 100
expect 0 'answered +2000' follow --entities 20 --steps 100 --summary
expect 0 '"answered":500,"ok":500,.*"reconnects":0' --json follow --entities 5 --steps 100 --summary
expect 0 '^ +1 +2 +[0-9.]+ +[0-9.]+ +OK' follow --entities 2 --steps 3
printf '670000,4880000\n670010,4880000\n670020,4880000\n' >"$work/path.csv"
expect 0 '"sequence":3,' --json follow --path "$work/path.csv"
# Bodies: a car's four wheels and its pose (heading east along the path), an avatar's disk.
expect 0 '"sequence":2,.*"body":\{"contacts":\[\{"x":670012,"y":4880001,"status":"OK".*"pose":\{"height"' \
    --json follow --path "$work/path.csv" --contacts "2 1 2 -1 -2 1 -2 -1"
expect 0 '"highest":\{"x":[0-9.]+,"y":[0-9.]+,"height":[0-9.]+,"triangles":[0-9]+' \
    --json follow --path "$work/path.csv" --radius 3
expect 1 'INVALID_ARGUMENT: FollowRequest.updates\[0\].footprint: two contacts' \
    follow --entities 1 --steps 1 --contacts "2 1 2 -1"

# Frames and datasets: longitude/latitude in and out, a local frame's heights about its origin,
# metres along a geodesic, the dataset listed and an unknown one refused, a reload from here.
expect 0 '^-72.9 +44.1 +OK +409.990' --frame EPSG:4326 query -- -72.9 44.1
expect 0 '^0 +0 +OK +209.990' --local=-72.9,44.1,200 query 0 0
expect 0 'length 4003.568, 6 samples' --frame EPSG:4326 sample --spacing 1000 -- -72.9 44.1 -72.85 44.1
expect 0 'datasets +default \(default\)' info
expect 1 "NOT_FOUND: GetTerrainInfoRequest.dataset: no dataset 'mars'" --dataset mars info
expect 1 'INVALID_ARGUMENT: QueryHeightsRequest.frame' --frame EPSG:0 query 670000 4880000
expect 0 'generation 1 .*unchanged default' reload
expect 2 'apply to --path' --frame EPSG:4326 follow --entities 1 --steps 1

# Bad input: exit 2 and a message, no crash.
expect 2 'odd number of coordinates' query 670000 4880000 1
expect 2 'bad number for x of point 1: "abc"' query abc 1
expect 2 'cannot open .*missing.csv' query --csv "$work/missing.csv"
printf '1,2\nnot a point\n' >"$work/bad.csv"
expect 2 'bad.csv:2: expected' query --csv "$work/bad.csv"
expect 2 'spacing must be > 0' sample 670000 4880000 670300 4880000 --spacing 0
expect 2 'spacing' sample 670000 4880000
expect 2 'must be at least 1' follow --entities 0
expect 2 'odd number of coordinates' follow --entities 1 --steps 1 --contacts "2 1 2"
expect 2 'one or the other' follow --entities 1 --steps 1 --contacts "2 1" --radius 1
expect 2 '' --timeout -1 info
expect 2 '' nonsense

# Edits (last: they change the ground the checks above read): a crater raised, its retry by id
# applied once, the version in info, a wall blocked; bad edits refused.
expect 0 '^670000 +4880000 +OK +[0-9.]+' query 670000 4880000
before=$(awk 'NR == 2 { print $4 }' "$work/out")
expect 0 '^terrain version 1: [0-9]+ triangles changed' edit --raise 25 --disk "670000 4880000 300" --id crater
expect 0 '^terrain version 1: edit crater was applied before' edit --raise 25 --disk "670000 4880000 300" --id crater
expect 0 '^670000 +4880000 +OK +[0-9.]+' query 670000 4880000
after=$(awk 'NR == 2 { print $4 }' "$work/out")
awk -v a="$after" -v b="$before" 'BEGIN { exit !(a - b == 25) }' || fail "raised by $after - $before, not 25"
expect 0 '"terrain_version":2,"triangles":[1-9]' --json edit --block --polygon "669000 4879000 671000 4879000 670000 4881000"
expect 0 'terrain_version +2' info
expect 2 'one region' edit --raise 1
expect 2 'one of --raise' edit --raise 1 --block --disk "0 0 1"
expect 2 'X Y RADIUS' edit --raise 1 --disk "0 0"
expect 1 'INVALID_ARGUMENT: EditTerrainRequest: raise and lower take an amount >= 0' edit --raise -1 --disk "670000 4880000 10"
expect 1 "NOT_FOUND: EditTerrainRequest.dataset: no dataset 'mars'" --dataset mars edit --raise 1 --disk "0 0 1"

[ "$failures" -eq 0 ] && exit 0
echo "$failures failures; server log:" >&2
cat "$log" >&2
exit 1
