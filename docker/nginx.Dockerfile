# nginx as the gRPC balancer of docker/compose.yaml, from the locally built base image (no
# registry): Debian 12's nginx (1.22, with HTTP/2 and the gRPC proxy module).
ARG BASE=terrain-follow/debian
FROM ${BASE}:bookworm-slim
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends nginx \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /var/log/*.log /var/log/apt \
 && rm -f /etc/nginx/sites-enabled/default \
 && mkdir -p /var/log/nginx \
 && ln -sf /dev/stdout /var/log/nginx/access.log && ln -sf /dev/stderr /var/log/nginx/error.log
STOPSIGNAL SIGQUIT
EXPOSE 50051
CMD ["nginx", "-g", "daemon off;"]
