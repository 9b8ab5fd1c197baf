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
    # mg_job_loss carries the job id in a label named "job", which Prometheus
    # reserves for the scrape job and renames to exported_job; keep the scrape
    # job in "job" and move the id to "job_id".
    metric_relabel_configs:
      - source_labels: [exported_job]
        regex: (.+)
        target_label: job_id
      - regex: exported_job
        action: labeldrop
