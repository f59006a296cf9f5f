# Prometheus for docker/compose.yaml's monitoring profile, from the locally built base image (no
# registry): Debian 12's prometheus (2.42), with docker/prometheus/prometheus.yml mounted.
ARG BASE=terrain-follow/debian
FROM ${BASE}:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends prometheus \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*.log /var/log/apt
USER prometheus
EXPOSE 9090
ENTRYPOINT ["/usr/bin/prometheus"]
# Its data in the package's own folder (owned by the prometheus user): a new volume mounted there
# starts with that ownership.
CMD ["--config.file=/etc/prometheus/prometheus.yml", \
     "--storage.tsdb.path=/var/lib/prometheus/metrics2", "--web.listen-address=:9090"]
