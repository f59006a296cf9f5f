# Redis as the edit feed of docker/compose.yaml's replicas (tf-server --edit-feed: edits ordered
# through Redis streams, docs/bodies-and-edits.md), from the locally built base image (no
# registry): Debian 12's redis-server (7.0). Every write is fsync'd before it is acknowledged.
ARG BASE=terrain-follow/debian
FROM ${BASE}:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends redis-server \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*.log /var/log/apt \
 && install -d -o redis -g redis -m 0750 /data
VOLUME /data
WORKDIR /data
EXPOSE 6379
USER redis
HEALTHCHECK --interval=5s --timeout=3s --start-period=10s --retries=5 \
    CMD ["redis-cli", "ping"]
# Reached only on the compose network; the stream is the order of every replica's edits.
CMD ["redis-server", "--bind", "0.0.0.0", "--protected-mode", "no", "--dir", "/data", \
     "--appendonly", "yes", "--appendfsync", "always", "--save", ""]
