#!/bin/sh
# The short load test of the suite, correctness only (no timings): tf-server on a pack of the
# bundled DEM and the null service beside it; tf-load against both, open loop and closed loop,
# must find every update answered once, in order, and the sampled heights equal to the pack's.
# The same with columnar messages (--wire columns), vehicles (bodies on four wheels) with churn,
# and edits of the terrain during a run.
# Then tf-load's own errors: an unreachable server and a check pack that is not the served one.
set -u
tf_server=$1 tf_pack=$2 tf_load=$3 terrain=$4
work=$(mktemp -d)
# The servers' pids go to files: start runs in a command substitution's subshell.
cleanup() {
  for f in "$work"/*.pid; do [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$tf_pack" build "$terrain" -o "$work/pack" >/dev/null 2>&1 || fail "tf-pack build"
start() {  # start NAME LOCATOR: a tf-server on a port of its own choosing, printed on stdout
  "$tf_server" --pack "$work/pack" --locator "$2" --listen 127.0.0.1:0 --metrics-listen off \
    --port-file "$work/$1.port" >"$work/$1.log" 2>&1 &
  echo $! >"$work/$1.pid"
  for _ in $(seq 400); do
    [ -s "$work/$1.port" ] && { cat "$work/$1.port"; return; }
    sleep 0.05
  done
  cat "$work/$1.log" >&2
  fail "tf-server --locator $2 did not start"
}
service=$(start service nas)
ceiling=$(start ceiling null)

"$tf_load" --server 127.0.0.1:"$service" --null-server 127.0.0.1:"$ceiling" --entities 300 \
  --streams 12 --rate 50 --batch 10 --count 30000 --warmup 0 --check-pack "$work/pack" \
  --check-every 7 --json >"$work/open.json" || fail "open loop: $(cat "$work/open.json")"
json() {  # json EXPRESSION: evaluates it over the open-loop report (d), prints it
  /usr/bin/python3 -c "import json, sys; d = json.load(open(sys.argv[1])); print($1)" \
    "$work/open.json"
}
[ "$(json 'd["service"]["correct"] and d["ceiling"]["correct"]')" = True ] ||
  fail "open loop not correct: $(cat "$work/open.json")"
[ "$(json 'd["ceiling"]["locator"]')" = null ] || fail "no ceiling run"
# The ceiling (null service) checks no heights; the service must have checked some.
[ "$(json 'd["service"]["checked"] > 0')" = True ] || fail "no heights checked"
"$tf_load" --server 127.0.0.1:"$service" --entities 2000 --streams 2 --batch 500 --mode closed \
  --rate 0 --count 40000 --warmup 0 --check-pack "$work/pack" || fail "closed loop"
# Columnar messages, open and closed loop, heights checked as for rows.
"$tf_load" --server 127.0.0.1:"$service" --null-server 127.0.0.1:"$ceiling" --wire columns \
  --entities 3000 --streams 3 --rate 20 --batch 250 --count 30000 --warmup 0 \
  --check-pack "$work/pack" --check-every 7 --json >"$work/columns.json" ||
  fail "columns: $(cat "$work/columns.json")"
/usr/bin/python3 -c 'import json, sys; d = json.load(open(sys.argv[1]))
sys.exit(not (d["spec"]["wire"] == "columns" and d["service"]["correct"] and
              d["ceiling"]["correct"] and d["service"]["checked"] > 0))' "$work/columns.json" ||
  fail "columns: not columnar, not correct or no heights checked: $(cat "$work/columns.json")"
"$tf_load" --server 127.0.0.1:"$service" --wire columns --entities 2000 --streams 2 --batch 500 \
  --mode closed --rate 0 --count 40000 --warmup 0 --check-pack "$work/pack" ||
  fail "columns, closed loop"

# Vehicles (bodies on 4 wheels), their streams reopened and entities replaced all the while (each
# new stream and id declares the body again): every wheel's ground and the pose checked.
"$tf_load" --server 127.0.0.1:"$service" --null-server 127.0.0.1:"$ceiling" \
  --contacts "2 0.8 2 -0.8 -2 0.8 -2 -0.8" --entities 400 --streams 4 --rate 30 --batch 50 \
  --speed 10 --count 24000 --warmup 0 --stream-lifetime 1 --entity-churn 0.2 \
  --check-pack "$work/pack" --check-every 5 --json >"$work/vehicles.json" ||
  fail "vehicles: $(cat "$work/vehicles.json")"
/usr/bin/python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); s = d["service"]
sys.exit(not (d["spec"]["body_contacts"] == 4 and s["correct"] and d["ceiling"]["correct"] and
              s["checked"] > 1000 and s["streams_reopened"] > 0 and s["entities_replaced"] > 0))' \
  "$work/vehicles.json" || fail "vehicles: not correct, unchecked or no churn: $(cat "$work/vehicles.json")"
# Edits every half second during a run: every checked answer against the version it names.
"$tf_load" --server 127.0.0.1:"$service" --entities 300 --streams 6 --rate 30 --batch 50 \
  --duration 3 --warmup 0 --edit-every 0.5 --check-pack "$work/pack" --check-every 3 \
  --json >"$work/edits.json" || fail "edits: $(cat "$work/edits.json")"
/usr/bin/python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))["service"]
sys.exit(not (s["correct"] and s["checked"] > 1000 and s["edits"]["count"] >= 4 and
              s["edits"]["never_seen"] <= 1))' "$work/edits.json" ||
  fail "edits: not correct, unchecked or unseen: $(cat "$work/edits.json")"
out=$("$tf_load" --server 127.0.0.1:"$service" --contacts "2 1 2 -1" --entities 4 --streams 1 \
  --count 8 2>&1) && fail "a two-wheeled body passed"
echo "$out" | grep -q 'two contacts' || fail "two contacts: $out"

out=$("$tf_load" --server 127.0.0.1:1 --entities 4 --streams 1 --count 4 2>&1) &&
  fail "an unreachable server passed"
echo "$out" | grep -q 'cannot reach 127.0.0.1:1' || fail "unreachable: $out"
# The same raster in the mesh layout: another pack (the served one is the grid layout).
"$tf_pack" build "$terrain" -o "$work/other" --layout mesh >/dev/null 2>&1
out=$("$tf_load" --server 127.0.0.1:"$service" --entities 4 --streams 1 --count 4 \
  --check-pack "$work/other" 2>&1) && fail "a foreign check pack passed"
echo "$out" | grep -q 'is not the served pack' || fail "foreign pack: $out"
out=$("$tf_load" --server 127.0.0.1:"$service" --entities 2 --streams 3 2>&1) &&
  fail "more streams than entities passed"
echo "ok"
