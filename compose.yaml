# A local run with monitoring: the service built from the Dockerfile, and
# Prometheus scraping its /metrics (served on its own port, 9090, which is
# not published). `docker compose up --build`, then
#   the API         http://127.0.0.1:8080 (playground at /)
#   Prometheus      http://127.0.0.1:9091 (try vibration_http_requests_total)
# deploy/grafana/vibration-service.json is a dashboard of the same metrics.
# scripts/check-deploy validates this file against the Compose
# specification, and runs the binary with its environment and Prometheus
# (Debian's) with its configuration.
services:
  vibration-service:
    build: .
    image: vibration-service:local
    ports:
      - "127.0.0.1:8080:8080"
    environment:
      VIBRATION_BIND: "0.0.0.0:8080"
      VIBRATION_METRICS_BIND: "0.0.0.0:9090"
      VIBRATION_WORKERS: "2"
      VIBRATION_MEMORY_BUDGET_BYTES: "1073741824"
      VIBRATION_LOG_FORMAT: json
    # as in Kubernetes: no writable root, no capabilities, no new privileges
    read_only: true
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    mem_limit: 2304m
    stop_grace_period: 35s
    restart: unless-stopped
  prometheus:
    # v3.5.0, a long-term-support release, pinned by digest (to update:
    # docker buildx imagetools inspect prom/prometheus:<tag>)
    image: prom/prometheus:v3.5.0@sha256:63805ebb8d2b3920190daf1cb14a60871b16fd38bed42b857a3182bc621f4996
    command: ["--config.file=/etc/prometheus/prometheus.yml"]
    volumes:
      - ./deploy/prometheus/prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "127.0.0.1:9091:9090"
    depends_on:
      - vibration-service
    restart: unless-stopped
