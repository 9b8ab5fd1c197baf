# mgserver with Prometheus and Grafana on one host:
#   docker compose -f deploy/compose.yaml up --build
# gRPC on 127.0.0.1:50051, metrics on 127.0.0.1:9464, Prometheus on
# 127.0.0.1:9090, Grafana on 127.0.0.1:3000 (dashboard "mgserve"). Ports are
# published on loopback only: no tokens file is configured here (see
# docs/deploy.md to add one before exposing the server).
name: mgserve

services:
  mgserver:
    build:
      context: ..
      dockerfile: Dockerfile
    image: mgserve:latest
    # The image's entry point sets --listen, --metrics-listen, --data and
    # --model; the rest comes from MG_* variables (flag names, upper case).
    environment:
      MG_WORKERS: "1"
      MG_QUEUE_LIMIT: "64"
      MG_RETENTION_HOURS: "168"
      MG_SHUTDOWN_GRACE_SECONDS: "90"
      MG_LOG_JSON: "true"
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9464:9464"
    volumes:
      - mgserve-data:/data
      # The model directory, read-only (empty: per-pixel jobs only).
      - ${MG_MODEL_DIR:-../models}:/models:ro
    stop_grace_period: 2m
    restart: unless-stopped

  prometheus:
    image: prom/prometheus:v2.42.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=15d
    volumes:
      - ./prometheus:/etc/prometheus:ro
      - prometheus-data:/prometheus
    ports:
      - "127.0.0.1:9090:9090"
    depends_on:
      - mgserver
    restart: unless-stopped

  grafana:
    image: grafana/grafana:10.4.2
    environment:
      GF_USERS_ALLOW_SIGN_UP: "false"
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/dashboards:/etc/grafana/dashboards:ro
      - grafana-data:/var/lib/grafana
    ports:
      - "127.0.0.1:3000:3000"
    depends_on:
      - prometheus
    restart: unless-stopped

volumes:
  mgserve-data:
  prometheus-data:
  grafana-data:
