# terrain-follow behind a gRPC load balancer, TLS on both legs, every image built here from the
# base images of scripts/docker-base (no registry):
#   certs     (one-shot) a throwaway CA, certificates for nginx and the replicas, a load-test token
#   pack      (one-shot) tf-pack builds /packs/terrain.pack from the bundled terrain or your DEM
#   redis     the edit feed: the replicas order their live edits through its streams
#   server-N  three tf-server replicas serving it over TLS with tokens, locked down, each with
#             its own edit log (volume edits-N) and the feed
#   nginx     the balancer on host port 50051 (TLS), sending new streams to serving replicas
#   loadtest  (profile loadtest) tf-load through nginx, heights checked against the pack
#   prometheus (profile monitoring) scraping the replicas' /metrics, on host port 9090
#
#   scripts/docker-base                                          # once: the base images
#   docker-compose -f docker/compose.yaml up --build -d          # bundled terrain
#   TERRAIN_DEM_DIR=$HOME/dem TERRAIN_DEM=/dem/N44W072.hgt \
#     docker-compose -f docker/compose.yaml up --build -d        # your DEM (any tf-pack input)
#   docker-compose -f docker/compose.yaml --profile loadtest run --rm loadtest
#   docker-compose -f docker/compose.yaml --profile monitoring up -d prometheus
#   docker-compose -f docker/compose.yaml down -v                # containers, network, volumes
#
# Environment (shell or docker/.env): TERRAIN_DEM_DIR, a host folder mounted read-only at /dem
# (default: the repository's data/); TERRAIN_DEM, the input inside the container (default: the
# bundled terrain); TERRAIN_PACK_ARGS, more `tf-pack build` options; TERRAIN_PORT, the
# balancer's host port (default 50051); TERRAIN_PROMETHEUS_PORT, Prometheus's (default 9090).
# docs/deployment.md has the rest, your own certificates and the Grafana dashboard
# (docker/grafana/terrain-follow.json) included.

x-build: &build
  context: ..
  dockerfile: docker/Dockerfile
  args:
    BUILD_JOBS: ${TERRAIN_BUILD_JOBS:-2}

x-server: &server
  image: terrain-follow:${TERRAIN_IMAGE_TAG:-latest}
  build: *build                  # the default target: the runtime image
  command: ["tf-server"]
  environment:
    TERRAIN_PACK: /packs/terrain.pack
    TERRAIN_LISTEN: 0.0.0.0:50051
    TERRAIN_METRICS_LISTEN: 0.0.0.0:9464
    TERRAIN_TLS_CERT: /certs/server.crt
    TERRAIN_TLS_KEY: /certs/server.key
    TERRAIN_TLS_CA: /certs/ca.crt  # what the image's health check trusts
    TERRAIN_TOKENS: /certs/tokens
    TERRAIN_LOG_LEVEL: ${TERRAIN_LOG_LEVEL:-info}
    # Edits (TerrainAdmin.EditTerrain, admin scope): each replica's log in its own volume,
    # every replica applying every edit in the feed's order.
    TERRAIN_EDITS_DIR: /edits
    TERRAIN_EDIT_FEED: redis://redis:6379
  volumes:
    - packs:/packs:ro
    - certs:/certs:ro
  depends_on:
    certs:
      condition: service_completed_successfully
    pack:
      condition: service_completed_successfully
    redis:
      condition: service_healthy
  # Locked down: nothing to write but /tmp, no capabilities, no privilege gained by exec.
  read_only: true
  tmpfs:
    - /tmp
  cap_drop: [ALL]
  security_opt: ["no-new-privileges:true"]
  # The image's HEALTHCHECK (grpc.health.v1 over TLS) decides when nginx starts.
  restart: unless-stopped
  stop_grace_period: 30s         # tf-server drains its streams on SIGTERM

services:
  certs:
    image: terrain-follow-certs:${TERRAIN_IMAGE_TAG:-latest}
    build:
      context: ..
      dockerfile: docker/certs.Dockerfile
    volumes:
      - certs:/certs
    restart: "no"

  pack:
    image: terrain-follow-tools:${TERRAIN_IMAGE_TAG:-latest}
    build:
      <<: *build
      target: tools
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
    read_only: true
    tmpfs:
      - /tmp
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    healthcheck:
      disable: true
    restart: "no"

  redis:
    image: terrain-follow-redis:${TERRAIN_IMAGE_TAG:-latest}
    build:
      context: ..
      dockerfile: docker/redis.Dockerfile
    volumes:
      - feed:/data
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

  server-1:
    <<: *server
    volumes: [packs:/packs:ro, certs:/certs:ro, edits-1:/edits]
  server-2:
    <<: *server
    volumes: [packs:/packs:ro, certs:/certs:ro, edits-2:/edits]
  server-3:
    <<: *server
    volumes: [packs:/packs:ro, certs:/certs:ro, edits-3:/edits]

  nginx:
    image: terrain-follow-nginx:${TERRAIN_IMAGE_TAG:-latest}
    build:
      context: ..
      dockerfile: docker/nginx.Dockerfile
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
      - certs:/certs:ro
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
    image: terrain-follow:${TERRAIN_IMAGE_TAG:-latest}
    profiles: ["loadtest"]
    command:
      - tf-load
      - --server
      - nginx:50051
      - --tls-ca
      - /certs/ca.crt
      - --token-file
      - /certs/loadtest.token
      - --entities
      - "1000"
      - --streams
      - "10"
      - --rate
      - "30"
      - --duration
      - "30"
      - --answer-timeout
      - "2"
      - --check-pack
      - /packs/terrain.pack
    volumes:
      - packs:/packs:ro
      - certs:/certs:ro
    depends_on:
      nginx:
        condition: service_started
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    healthcheck:
      disable: true
    restart: "no"

  prometheus:
    image: terrain-follow-prometheus:${TERRAIN_IMAGE_TAG:-latest}
    profiles: ["monitoring"]
    build:
      context: ..
      dockerfile: docker/prometheus.Dockerfile
    volumes:
      - ./prometheus/prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - prometheus:/var/lib/prometheus
    ports:
      - "${TERRAIN_PROMETHEUS_PORT:-9090}:9090"
    depends_on:
      server-1:
        condition: service_healthy
      server-2:
        condition: service_healthy
      server-3:
        condition: service_healthy
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    restart: unless-stopped

volumes:
  packs: {}
  certs: {}
  feed: {}
  edits-1: {}
  edits-2: {}
  edits-3: {}
  prometheus: {}
