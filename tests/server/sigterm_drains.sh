#!/bin/sh
# tf-server on the bundled terrain: SIGTERM once it serves, then it must exit 0 within seconds.
set -u
server=$1
log=$(mktemp)
"$server" --listen 127.0.0.1:0 --metrics-listen off >"$log" 2>&1 &
pid=$!
for _ in $(seq 100); do
  grep -q 'serving terrain.v1.TerrainService' "$log" && break
  sleep 0.1
done
grep -q 'serving terrain.v1.TerrainService' "$log" || { cat "$log"; kill "$pid"; exit 1; }
kill -TERM "$pid"
wait "$pid"
rc=$?
cat "$log"
rm -f "$log"
[ "$rc" -eq 0 ] && exit 0
echo "tf-server exited with $rc after SIGTERM" >&2
exit 1
