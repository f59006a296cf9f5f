# Prometheus scraping the three tf-server replicas of docker/compose.yaml (profile monitoring),
# each on its metrics port (TERRAIN_METRICS_LISTEN, plain HTTP on the compose network only).
global:
  scrape_interval: 5s
  evaluation_interval: 5s
scrape_configs:
  - job_name: terrain-follow
    metrics_path: /metrics
    static_configs:
      - targets: ["server-1:9464", "server-2:9464", "server-3:9464"]
