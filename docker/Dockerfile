# terrain-follow on Debian 12, from base images built here (scripts/docker-base: debootstrap, no
# registry). The build context is the repository root. Two images from one build:
#
#   docker build -f docker/Dockerfile -t terrain-follow .                 # runtime (the default)
#   docker build -f docker/Dockerfile --target tools -t terrain-follow-tools .
#
# runtime: tf-server (packs and ESRI ASCII grids, no GDAL), tf-client, tf-load, the bundled
#          terrain; non-root, fit for a read-only root file system. What replicas run.
# tools:   the same plus tf-pack and GDAL: builds packs from any raster or TIN (the one-shot
#          `pack` service of docker/compose.yaml).
# docs/deployment.md has the rest (packs under /packs, TLS, the environment, compose).

ARG BASE=terrain-follow/debian

# ---- build: the project's own scripts/setup (Debian packages, then a Release build) ----
FROM ${BASE}:bookworm AS build

# Parallel compile jobs (`cmake --build` reads CMAKE_BUILD_PARALLEL_LEVEL). The tests, docs and
# most scripts are not in the build context (.dockerignore): the images need none of them.
ARG BUILD_JOBS=2
ENV DEBIAN_FRONTEND=noninteractive \
    CMAKE_BUILD_PARALLEL_LEVEL=${BUILD_JOBS}

WORKDIR /src
# The packages first, on their own layer: it is reused until scripts/setup changes.
COPY scripts/setup scripts/setup
RUN scripts/setup --no-build && rm -rf /var/lib/apt/lists/*

COPY . .
# Two configurations of one tree, only the commands the images carry: build/ (tf-pack, tf-client,
# tf-load, a tf-server with every reader) and build-lean/ for a tf-server without the input
# readers (no GDAL in the runtime image), the second mostly from ccache. No cache mount: Debian
# 12's Docker has no BuildKit (buildx is not packaged), so this builds with the classic builder,
# and a source change rebuilds from here.
ENV CCACHE_DIR=/tmp/ccache
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DTERRAIN_BUILD_TESTS=OFF \
          -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null \
 && cmake --build build --target tf-pack tf-client tf-load tf-server \
 && cmake -S . -B build-lean -G Ninja -DCMAKE_BUILD_TYPE=Release -DTERRAIN_BUILD_TESTS=OFF \
          -DTERRAIN_SERVER_READERS=OFF -DCMAKE_CXX_COMPILER_LAUNCHER=ccache >/dev/null \
 && cmake --build build-lean --target tf-server \
 && mkdir -p /out/runtime /out/tools /out/share \
 && build/loader/tf_pack/tf-pack build data/default_terrain.asc -o /out/share/default_terrain.pack \
 && cp data/default_terrain.asc data/default_terrain.prj data/README.md /out/share/ \
 && install -m 0755 build-lean/server/tf-server build/client/tf-client build/loadtest/tf-load \
      /out/runtime/ \
 && install -m 0755 build/loader/tf_pack/tf-pack build/server/tf-server /out/tools/ \
 && strip --strip-unneeded /out/runtime/* /out/tools/* && ls -l /out/runtime /out/tools \
 && rm -rf /tmp/ccache

# ---- runtime: tf-server, tf-client, tf-load and their libraries; a non-root user ----
FROM ${BASE}:bookworm-slim AS runtime

LABEL org.opencontainers.image.title="terrain-follow" \
      org.opencontainers.image.description="tf-server, the gRPC terrain-height service (terrain.v1.TerrainService), with tf-client and tf-load"

# What tf-server, tf-client and tf-load link (readelf -d NEEDED, dpkg -S on Debian 12; libproj25
# brings proj-data, the EPSG database request frames are read from). The build
# fails below if one is missing.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libabsl20220623 libbullet3.24 libembree3-3 libfmt9 libgmp10 libgrpc++1.51 libgrpc29 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libprotobuf32 libspdlog1.10 \
      libcpp-httplib0.11 libhiredis0.14 libproj25 libssl3 libstdc++6 libxxhash0 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*

RUN groupadd --system --gid 10001 terrain \
 && useradd --system --uid 10001 --gid terrain --no-create-home --home-dir /nonexistent \
            --shell /usr/sbin/nologin terrain \
 && install -d -o terrain -g terrain -m 0755 /packs /edits

COPY --from=build /out/runtime/ /usr/local/bin/
# The bundled terrain as its source (with its origin and licence) and as a pack made from it at
# build time, with the CRS that GDAL read (the runtime's tf-server reads packs; no GDAL here).
COPY --from=build /out/share/ /usr/local/share/terrain-follow/
COPY docker/entrypoint.sh /usr/local/bin/terrain-entrypoint
RUN chmod 0755 /usr/local/bin/terrain-entrypoint \
 && if ldd /usr/local/bin/tf-* | grep 'not found'; then \
      echo "runtime stage: shared libraries missing (see above)" >&2; exit 1; \
    fi \
 && tf-server --help >/dev/null && tf-client --help >/dev/null && tf-load --help >/dev/null

# tf-server's options, each also an environment variable TERRAIN_<NAME> (tf-server --help). The
# bundled terrain's pack is served unless another pack or a terrain is given (TERRAIN_PACK or
# --pack replace it; with --terrain or TERRAIN_TERRAIN the entrypoint drops it, since tf-server
# refuses a pack and a terrain together).
#
# A container's address is not loopback: tf-server refuses plaintext there unless told. Give it
# TLS (TERRAIN_TLS_CERT, TERRAIN_TLS_KEY: docs/deployment.md) or, on a network that is yours
# alone, TERRAIN_INSECURE=1.
ENV TERRAIN_PACK=/usr/local/share/terrain-follow/default_terrain.pack \
    TERRAIN_LISTEN=0.0.0.0:50051 \
    TERRAIN_METRICS_LISTEN=0.0.0.0:9464

# Packs (tf-pack build ... -o /packs/NAME): a volume, written by the tools image.
VOLUME /packs
WORKDIR /packs
# gRPC (terrain.v1.TerrainService, grpc.health.v1, reflection); Prometheus GET /metrics.
EXPOSE 50051 9464
USER terrain

# grpc.health.v1 says SERVING once the terrain is loaded (the health service needs no token); the
# port follows TERRAIN_LISTEN, and TLS the server's certificate when it has one.
HEALTHCHECK --interval=15s --timeout=5s --start-period=60s --retries=3 \
    CMD ["/usr/local/bin/terrain-entrypoint", "health"]

ENTRYPOINT ["/usr/local/bin/terrain-entrypoint"]
CMD ["tf-server"]

# ---- tools: the runtime plus tf-pack (and a tf-server with every reader) and GDAL ----
FROM runtime AS tools
USER root
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libexpat1 libgdal32 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*
COPY --from=build /out/tools/tf-pack /usr/local/bin/tf-pack
COPY --from=build /out/tools/tf-server /usr/local/bin/tf-server
RUN if ldd /usr/local/bin/tf-* | grep 'not found'; then \
      echo "tools stage: shared libraries missing (see above)" >&2; exit 1; \
    fi \
 && tf-pack --help >/dev/null && tf-server --help >/dev/null
USER terrain

# The last stage is the default target: `docker build` without --target makes the runtime image.
# REVISION labels a rebuild (a rolling update's new image differs from the old in this alone).
FROM runtime
ARG REVISION=dev
LABEL org.opencontainers.image.revision=${REVISION}
