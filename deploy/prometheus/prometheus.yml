# Prometheus scraping vte-server (docker-compose: deploy/docker-compose.yml).
# The target is the compose service name and the metrics port of
# deploy/server.pbtxt; the deploy smoke test (tests/deploy) runs the real
# Prometheus with this file, only the targets rewritten to loopback.
global:
  scrape_interval: 5s
  scrape_timeout: 4s
  evaluation_interval: 5s

scrape_configs:
  - job_name: vte-server
    metrics_path: /metrics
    static_configs:
      - targets: ["vte-server:8501"]
