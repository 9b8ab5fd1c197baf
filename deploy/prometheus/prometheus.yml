# Prometheus for the compose stack (deploy/compose.yaml mounts this folder at
# /etc/prometheus). In Kubernetes, scrape through deploy/kubernetes/podmonitor.yaml
# (Prometheus Operator) or the pods' prometheus.io/* annotations.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - alerts.yml

scrape_configs:
  - job_name: mgserve
    metrics_path: /metrics
    static_configs:
      - targets: ["mgserver:9464"]
