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
    # The image's HEALTHCHECK, here with a start period for a slow model load;
    # Prometheus starts once this passes.
    healthcheck:
      test: ["CMD", "mgclient", "--server", "127.0.0.1:50051", "health"]
      interval: 10s
      timeout: 5s
      start_period: 5m
    # Memory reserved = limit: the allocator keeps its peak (docs/deploy.md).
    deploy:
      resources:
        limits:
          cpus: "4"
          memory: 8g
        reservations:
          memory: 8g
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]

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
      mgserver:
        condition: service_healthy
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://localhost:9090/-/ready"]
      interval: 10s
      timeout: 5s
    deploy:
      resources:
        limits:
          cpus: "1"
          memory: 1g
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]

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
      prometheus:
        condition: service_healthy
    restart: unless-stopped
    healthcheck:
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://localhost:3000/api/health"]
      interval: 10s
      timeout: 5s
    deploy:
      resources:
        limits:
          cpus: "1"
          memory: 512m
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]

  # Scale-out profile: two replicas on one PostgreSQL job store and one
  # shared data volume (docs/deploy.md, "Scale-out"):
  #   docker compose -f deploy/compose.yaml --profile scale-out up --build
  # Replica a on 127.0.0.1:50061, b on 127.0.0.1:50062; either serves any
  # job. Set MG_PG_PASSWORD before exposing anything.
  postgres:
    profiles: ["scale-out"]
    image: postgres:15
    environment:
      POSTGRES_USER: mgserve
      POSTGRES_DB: mgserve
      POSTGRES_PASSWORD: ${MG_PG_PASSWORD:-mgserve}
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "mgserve", "-d", "mgserve"]
      interval: 5s
    restart: unless-stopped

  mgserver-a: &replica
    profiles: ["scale-out"]
    image: mgserve:latest
    depends_on:
      postgres:
        condition: service_healthy
    environment: &replica-environment
      MG_STORE: postgresql://mgserve:${MG_PG_PASSWORD:-mgserve}@postgres:5432/mgserve
      MG_REPLICA: mgserver-a
      MG_WORKERS: "1"
      MG_SHUTDOWN_GRACE_SECONDS: "90"
      MG_LOG_JSON: "true"
    ports:
      - "127.0.0.1:50061:50051"
    volumes:
      - mgserve-shared-data:/data
      - ${MG_MODEL_DIR:-../models}:/models:ro
    stop_grace_period: 2m
    restart: unless-stopped

  mgserver-b:
    <<: *replica
    environment:
      <<: *replica-environment
      MG_REPLICA: mgserver-b
    ports:
      - "127.0.0.1:50062:50051"

volumes:
  mgserve-data:
  mgserve-shared-data:
  postgres-data:
  prometheus-data:
  grafana-data:
