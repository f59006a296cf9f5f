#!/bin/sh
# The `certs` service (docker/compose.yaml): test certificates and a token in /certs, once. The
# files stay in the certs volume, so every later `up` keeps them; `down -v` removes them.
set -eu
dir=/certs
if [ -f "$dir/ca.crt" ] && [ -f "$dir/server.crt" ] && [ -f "$dir/tokens" ]; then
  echo "certs: kept the certificates and tokens already in $dir"
  exit 0
fi
make-test-certs "$dir" nginx terrain-replica server-1 server-2 server-3
token=$(openssl rand -hex 24)
editor=$(openssl rand -hex 24)  # every scope: a load test that also edits (tf-load --edit-every)
printf '# name token scopes (docs/security.md)\nloadtest %s\neditor %s *\n' "$token" "$editor" \
  > "$dir/tokens"
printf '%s\n' "$token" > "$dir/loadtest.token"
printf '%s\n' "$editor" > "$dir/editor.token"
# The replicas and nginx run as other users: they read the keys, nobody else writes them.
chmod 0644 "$dir"/*.crt "$dir/loadtest.token"
chmod 0640 "$dir"/*.key "$dir/tokens" "$dir/editor.token"
chgrp 10001 "$dir"/*.key "$dir/tokens" "$dir/loadtest.token" "$dir/editor.token"
echo "certs: made a CA, certificates for nginx and the replicas, and load-test tokens in $dir"
