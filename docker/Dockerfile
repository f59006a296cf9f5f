# terrain-follow: tf-server (the gRPC terrain-height service), tf-pack, tf-client and tf-load on
# Debian 12. The build context is the repository root:
#
#   docker build -f docker/Dockerfile -t terrain-follow .
#   docker run --rm -p 50051:50051 -p 9464:9464 terrain-follow        # the bundled terrain
#
# docs/deployment.md has the rest (packs under /packs, the environment, compose, the health check);
# scripts/container-check builds and checks this image without a Docker engine (buildah).

# ---- build: the project's own scripts/setup (Debian packages, then a Release build in build/) ----
FROM debian:bookworm AS build

# Parallel compile jobs (scripts/setup builds with `cmake --build`, which reads
# CMAKE_BUILD_PARALLEL_LEVEL); the test suite is left out of the image build unless asked for.
ARG BUILD_JOBS=2
ARG BUILD_TESTS=OFF
ENV DEBIAN_FRONTEND=noninteractive \
    CMAKE_BUILD_PARALLEL_LEVEL=${BUILD_JOBS} \
    CCACHE_DIR=/var/cache/ccache

WORKDIR /src
# The packages first, on their own layer: it is reused until scripts/setup changes.
COPY scripts/setup scripts/setup
RUN scripts/setup --no-build && rm -rf /var/lib/apt/lists/*

COPY . .
# scripts/setup configures build/ (Ninja, Release, ccache) and builds everything; configuring
# first only records TERRAIN_BUILD_TESTS in build/'s cache, which setup's configure keeps. The
# ccache cache mount makes rebuilds after a source change incremental (BuildKit, buildah).
RUN --mount=type=cache,id=terrain-follow-ccache,target=/var/cache/ccache \
    cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DTERRAIN_BUILD_TESTS=${BUILD_TESTS} >/dev/null \
 && scripts/setup \
 && mkdir -p /out/bin \
 && for name in tf-server tf-pack tf-client tf-load; do \
      found=$(find build -type f -name "$name" -perm -u+x -not -path '*/CMakeFiles/*' | head -n 1); \
      if [ -n "$found" ]; then install -m 0755 "$found" /out/bin/; \
      elif [ "$name" != tf-load ]; then echo "build stage: no $name in build/" >&2; exit 1; fi; \
    done \
 && strip --strip-unneeded /out/bin/* && ls -l /out/bin

# ---- runtime: the binaries, their shared libraries, the bundled terrain, a non-root user ----
FROM debian:bookworm-slim

LABEL org.opencontainers.image.title="terrain-follow" \
      org.opencontainers.image.description="tf-server, the gRPC terrain-height service (terrain.v1.TerrainService), with tf-pack, tf-client and tf-load"

# What tf-server, tf-pack, tf-client and tf-load link (readelf -d NEEDED, dpkg -S on Debian 12);
# libgdal32 brings GDAL's and PROJ's data packages as dependencies.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libabsl20220623 \
      libembree3-3 \
      libexpat1 \
      libfmt9 \
      libgdal32 \
      libgmp10 \
      libgrpc++1.51 \
      libgrpc29 \
      libprotobuf32 \
      libspdlog1.10 \
      libstdc++6 \
      libxxhash0 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb

RUN groupadd --system --gid 10001 terrain \
 && useradd --system --uid 10001 --gid terrain --no-create-home --home-dir /nonexistent \
            --shell /usr/sbin/nologin terrain \
 && install -d -o terrain -g terrain -m 0755 /packs

COPY --from=build /out/bin/ /usr/local/bin/
COPY data/default_terrain.asc data/default_terrain.prj data/README.md /usr/local/share/terrain-follow/
COPY docker/entrypoint.sh /usr/local/bin/terrain-entrypoint
# Fails the image build when a shared library is missing from the list above.
RUN chmod 0755 /usr/local/bin/terrain-entrypoint \
 && if ldd /usr/local/bin/tf-* | grep 'not found'; then \
      echo "runtime stage: shared libraries missing (see above)" >&2; exit 1; \
    fi \
 && tf-server --help >/dev/null && tf-pack --help >/dev/null && tf-client --help >/dev/null

# tf-server's options, each also an environment variable TERRAIN_<NAME> (tf-server --help). The
# compiled-in default terrain points into the build tree, so the bundled copy is named here; it
# is served unless a pack is given (TERRAIN_PACK=/packs/NAME, or --pack: the entrypoint then drops
# this default, since tf-server refuses both; TERRAIN_TERRAIN= (empty) does the same).
ENV TERRAIN_TERRAIN=/usr/local/share/terrain-follow/default_terrain.asc \
    TERRAIN_LISTEN=0.0.0.0:50051 \
    TERRAIN_METRICS_LISTEN=0.0.0.0:9464

# Packs (tf-pack build ... -o /packs/NAME): a volume, written by the one-shot pack service.
VOLUME /packs
WORKDIR /packs
# gRPC (terrain.v1.TerrainService, grpc.health.v1, reflection); Prometheus GET /metrics.
EXPOSE 50051 9464
USER terrain

# grpc.health.v1 says SERVING once the terrain is loaded; the port follows TERRAIN_LISTEN.
HEALTHCHECK --interval=15s --timeout=5s --start-period=60s --retries=3 \
    CMD tf-client health --timeout 3 --server "127.0.0.1:${TERRAIN_LISTEN##*:}"

ENTRYPOINT ["/usr/local/bin/terrain-entrypoint"]
CMD ["tf-server"]
