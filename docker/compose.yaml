# terrain-follow behind a gRPC load balancer: a one-shot `pack` service builds /packs/terrain.pack
# (tf-pack), three tf-server replicas serve it once that has succeeded, nginx balances gRPC
# across them on port 50051, and `loadtest` (profile loadtest) runs tf-load against nginx.
#
#   docker compose -f docker/compose.yaml up --build -d          # bundled terrain
#   TERRAIN_DEM_DIR=$HOME/dem TERRAIN_DEM=/dem/N44W072.hgt \
#     docker compose -f docker/compose.yaml up --build -d        # your DEM (any tf-pack input)
#   docker compose -f docker/compose.yaml --profile loadtest run --rm loadtest
#   docker compose -f docker/compose.yaml down                   # add -v to drop the packs volume
#
# Environment (shell or docker/.env): TERRAIN_DEM_DIR, a host folder mounted read-only at /dem
# (default: the repository's data/); TERRAIN_DEM, the input inside the container (default: the
# terrain bundled in the image); TERRAIN_PACK_ARGS, more `tf-pack build` options (e.g.
# "--tin-error 0.5"); TERRAIN_PORT, the balancer's host port (default 50051). docs/deployment.md
# has the rest.

x-image: &image
  image: terrain-follow:${TERRAIN_IMAGE_TAG:-latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile

x-server: &server
  <<: *image
  command: ["tf-server"]
  environment:
    TERRAIN_PACK: /packs/terrain.pack
    TERRAIN_TERRAIN: ""            # not the bundled terrain: tf-server takes a pack or a terrain
    TERRAIN_LISTEN: 0.0.0.0:50051
    TERRAIN_METRICS_LISTEN: 0.0.0.0:9464
    TERRAIN_LOG_LEVEL: ${TERRAIN_LOG_LEVEL:-info}
  volumes:
    - packs:/packs:ro
  depends_on:
    pack:
      condition: service_completed_successfully
  # The image's HEALTHCHECK (tf-client health) decides when nginx starts.
  restart: unless-stopped
  stop_grace_period: 30s         # tf-server drains its streams on SIGTERM

services:
  pack:
    <<: *image
    # sh -c: TERRAIN_PACK_ARGS splits into options; an empty TERRAIN_DEM means the bundled terrain.
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        exec tf-pack build "$${TERRAIN_DEM:-/usr/local/share/terrain-follow/default_terrain.asc}"
        -o /packs/terrain.pack $${TERRAIN_PACK_ARGS:-}
    environment:
      TERRAIN_DEM: ${TERRAIN_DEM:-}
      TERRAIN_PACK_ARGS: ${TERRAIN_PACK_ARGS:-}
    volumes:
      - packs:/packs
      - ${TERRAIN_DEM_DIR:-../data}:/dem:ro
    healthcheck:
      disable: true
    restart: "no"

  server-1:
    <<: *server
  server-2:
    <<: *server
  server-3:
    <<: *server

  nginx:
    image: nginx:1.25
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    ports:
      - "${TERRAIN_PORT:-50051}:50051"
    depends_on:
      server-1:
        condition: service_healthy
      server-2:
        condition: service_healthy
      server-3:
        condition: service_healthy
    restart: unless-stopped

  loadtest:
    <<: *image
    profiles: ["loadtest"]
    command:
      - tf-load
      - --server
      - nginx:50051
      - --entities
      - "1000"
      - --streams
      - "10"
      - --rate
      - "30"
      - --duration
      - "30"
      - --check-pack
      - /packs/terrain.pack
    volumes:
      - packs:/packs:ro
    depends_on:
      nginx:
        condition: service_started
    healthcheck:
      disable: true
    restart: "no"

volumes:
  packs: {}
