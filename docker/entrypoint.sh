#!/bin/sh
# The image's entrypoint: runs its arguments (CMD: tf-server); arguments that start with '-' are
# tf-server's options (docker run IMAGE --pack /packs/NAME); `health` is the HEALTHCHECK.
#
# The image sets TERRAIN_PACK to the bundled terrain's pack so that a bare `docker run` serves
# it. tf-server refuses a pack and a terrain at once, so when tf-server is given a terrain
# (TERRAIN_TERRAIN, --terrain) or a catalogue folder (TERRAIN_CATALOGUE, --catalogue), that
# bundled default steps aside here; another pack (--pack, or TERRAIN_PACK set) replaces it anyway.
set -eu

bundled=/usr/local/share/terrain-follow/default_terrain.pack

case "${1:-}" in
  -*) set -- tf-server "$@" ;;
  health)
    # grpc.health.v1 on the server's own port, over TLS when it serves TLS: the CA to trust is
    # TERRAIN_TLS_CA (tf-client's), the name checked is the certificate's localhost / 127.0.0.1.
    port=${TERRAIN_LISTEN##*:}
    if [ -n "${TERRAIN_TLS_CERT:-}" ]; then
      exec tf-client health --timeout 3 --server "127.0.0.1:$port" --tls
    fi
    exec tf-client health --timeout 3 --server "127.0.0.1:$port" ;;
esac

if [ "${1:-}" = tf-server ] || [ "${1:-}" = /usr/local/bin/tf-server ]; then
  if [ "${TERRAIN_PACK:-}" = "$bundled" ]; then
    other=""
    [ -n "${TERRAIN_TERRAIN:-}" ] && other=yes
    [ -n "${TERRAIN_CATALOGUE:-}" ] && other=yes
    for arg in "$@"; do
      case "$arg" in
        --terrain|--terrain=*|--catalogue|--catalogue=*) other=yes ;;
      esac
    done
    [ -z "$other" ] || unset TERRAIN_PACK
  fi
fi

exec "$@"
