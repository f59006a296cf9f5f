#!/bin/sh
# tf-server serves every call on its own polled queues by default, so gRPC's callback API never
# starts its two polling threads ("nexting_thread"), which would double a message's cost; with
# --poll-threads 0 (the callback API) they run.
set -u
server=$1
# Prints the count of callback polling threads of a server started with "$@".
nexting_threads() {
  log=$(mktemp)
  "$server" --listen 127.0.0.1:0 --metrics-listen off "$@" >"$log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do
    grep -q 'serving terrain.v1.TerrainService' "$log" && break
    sleep 0.1
  done
  grep -q 'serving terrain.v1.TerrainService' "$log" || { cat "$log" >&2; kill "$pid"; exit 1; }
  count=$(cat /proc/"$pid"/task/*/comm | grep -c '^nexting_thread')
  kill -TERM "$pid"
  wait "$pid"
  rm -f "$log"
  echo "$count"
}
polled=$(nexting_threads) || exit 1
callback=$(nexting_threads --poll-threads 0) || exit 1
echo "callback polling threads: $polled by default, $callback with --poll-threads 0"
[ "$polled" -eq 0 ] || { echo "the default started gRPC's callback threads" >&2; exit 1; }
[ "$callback" -gt 0 ] || { echo "no callback threads with --poll-threads 0: test cannot tell" >&2; exit 1; }
