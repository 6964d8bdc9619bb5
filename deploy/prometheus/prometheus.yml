# Prometheus for compose.yaml: scrapes the service's --metrics-bind port.
global:
  scrape_interval: 5s
scrape_configs:
  - job_name: vibration-service
    metrics_path: /metrics
    static_configs:
      - targets: ["vibration-service:9090"]
