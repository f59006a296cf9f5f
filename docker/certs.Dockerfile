# The compose deployment's one-shot `certs` service: makes a throwaway CA, certificates for nginx
# and the replicas, and a token for the load test, into the certs volume, unless they are there
# (scripts/make-test-certs; openssl from Debian). Your own certificates: docs/deployment.md.
ARG BASE=terrain-follow/debian
FROM ${BASE}:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends openssl \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*
COPY scripts/make-test-certs /usr/local/bin/make-test-certs
COPY docker/make-certs.sh /usr/local/bin/make-certs
ENTRYPOINT ["/usr/local/bin/make-certs"]
