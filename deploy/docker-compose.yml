# vte-server with Prometheus and Grafana, and a one-shot rollout client.
#   docker compose -f deploy/docker-compose.yml up -d --build
#   docker compose -f deploy/docker-compose.yml run --rm rollout
# The repository's models/ folder is the server's model repository: a new
# version written into models/<model>/ (as <version>.tmp, then renamed) is
# loaded within a second, without a restart. deploy/README.md has more.
name: vte

services:
  vte-server:
    image: vte:0.1.0
    build:
      context: ..
      dockerfile: Dockerfile
    command: ["vte-server", "--config", "deploy/server.pbtxt"]
    ports:
      - "8500:8500"  # gRPC
      - "8501:8501"  # Prometheus /metrics
    volumes:
      - type: bind
        source: ../models
        target: /opt/vte/models
        read_only: true
    healthcheck:
      test: ["CMD", "vte-client", "health", "--server", "localhost:8500", "--timeout", "5"]
      interval: 10s
      timeout: 6s
      retries: 3
      start_period: 60s
    # SIGTERM drains: 2 s notice + up to 10 s for calls in flight
    stop_signal: SIGTERM
    stop_grace_period: 15s
    restart: unless-stopped

  prometheus:
    image: prom/prometheus:v2.42.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=7d
    ports:
      - "9090:9090"
    volumes:
      - type: bind
        source: ./prometheus/prometheus.yml
        target: /etc/prometheus/prometheus.yml
        read_only: true
      - prometheus-data:/prometheus
    depends_on:
      - vte-server
    restart: unless-stopped

  grafana:
    image: grafana/grafana:10.4.2
    environment:
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
    ports:
      - "3000:3000"
    volumes:
      - type: bind
        source: ./grafana/provisioning
        target: /etc/grafana/provisioning
        read_only: true
      - type: bind
        source: ./grafana/dashboards
        target: /var/lib/grafana/dashboards
        read_only: true
    depends_on:
      - prometheus
    restart: unless-stopped

  # One rollout per level of Hopper: a held-out demonstration is collected
  # from the shipped SAC level policies (collection seed 1; the training
  # data uses seed 0), then vte-client embeds it and runs an episode calling
  # Act every step.
  rollout:
    image: vte:0.1.0
    depends_on:
      vte-server:
        condition: service_healthy
    entrypoint: ["/bin/sh", "-ec"]
    command:
      - |
        vte-trainer collect --env hopper --policies artifacts/level-policies/hopper --episodes 0 --demos 1 --seed 1 --num_envs 3 --out /tmp/demos_hopper.h5
        for episode in 0 1 2; do
          vte-client rollout --server vte-server:8500 --model hopper --demo /tmp/demos_hopper.h5:$$episode --episodes 1
        done
    restart: "no"

volumes:
  prometheus-data:
