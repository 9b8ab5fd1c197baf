# Scrape config for clusters running the Prometheus Operator (not part of
# kustomization.yaml, as it needs the operator's CRDs):
#   kubectl apply -f deploy/kubernetes/podmonitor.yaml
# Load deploy/prometheus/alerts.yml as a PrometheusRule (its "groups" go under
# spec). Without the operator, a kubernetes-pods scrape job picks the pods up
# through their prometheus.io/* annotations.
apiVersion: monitoring.coreos.com/v1
kind: PodMonitor
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  jobLabel: app.kubernetes.io/name
  selector:
    matchLabels:
      app.kubernetes.io/name: mgserve
  podMetricsEndpoints:
    - port: metrics
      path: /metrics
      interval: 15s
