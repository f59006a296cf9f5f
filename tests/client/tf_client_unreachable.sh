#!/bin/sh
# tf-client against a server that is not there: exit 1 with one line on stderr naming the address.
# Usage: tf_client_unreachable.sh TF_CLIENT
set -u
client=$1
err=$(mktemp)
trap 'rm -f "$err"' EXIT
status=0
for command in info health "query 1 2" "follow --entities 1 --steps 1" "sample 1 2 --spacing 1"; do
  # shellcheck disable=SC2086 # the command's words are meant to split
  "$client" --server 127.0.0.1:1 --timeout 5 $command >/dev/null 2>"$err"
  rc=$?
  if [ "$rc" -ne 1 ]; then
    echo "tf-client $command exited $rc, not 1" >&2
    status=1
  fi
  if [ "$(wc -l <"$err")" -ne 1 ] || ! grep -q '^tf-client: cannot reach 127.0.0.1:1: ' "$err"; then
    echo "tf-client $command: unexpected stderr: $(cat "$err")" >&2
    status=1
  fi
done
exit $status
