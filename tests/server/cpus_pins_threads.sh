#!/bin/sh
# tf-server --cpus 1: every one of its threads may run on one CPU only, the threads gRPC starts
# after the pinning included; --cpus beyond the machine fails the start with a message.
set -u
server=$1
log=$(mktemp)
"$server" --listen 127.0.0.1:0 --metrics-listen off --cpus 1 >"$log" 2>&1 &
pid=$!
for _ in $(seq 100); do
  grep -q 'serving terrain.v1.TerrainService' "$log" && break
  sleep 0.1
done
lists=$(cat /proc/"$pid"/task/*/status | sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' | sort -u)
threads=$(ls /proc/"$pid"/task | wc -l)
kill -TERM "$pid"
wait "$pid"
cat "$log"
rm -f "$log"
echo "threads: $threads, CPU lists: $lists"
case "$lists" in
  *[,-]* | "") echo "a thread may run on more than one CPU" >&2; exit 1 ;;
esac
[ "$(echo "$lists" | wc -l)" -eq 1 ] || { echo "threads pinned to different CPUs" >&2; exit 1; }

out=$("$server" --listen 127.0.0.1:0 --metrics-listen off --cpus 4096 2>&1)
rc=$?
echo "$out" | tail -1
[ "$rc" -ne 0 ] || { echo "--cpus 4096 started" >&2; exit 1; }
echo "$out" | grep -q 'CPUs are available' || { echo "no message for --cpus 4096" >&2; exit 1; }
