# KEDA scales the replicas on the shared queue: the metrics leader reports
# the cluster's QUEUED jobs as mg_queue_depth, the other replicas 0, so
# max() is the queue and KEDA
# (AverageValue) aims at `threshold` waiting jobs per replica. Busy workers
# count too, so a cluster that is working off its queue is not shrunk.
# Needs KEDA (keda.sh) and the Prometheus that scrapes the pods
# (podmonitor.yaml).
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  scaleTargetRef:
    name: mgserve
  minReplicaCount: 2
  maxReplicaCount: 12
  cooldownPeriod: 600  # jobs run for minutes: shrink slowly
  triggers:
    - type: prometheus
      metadata:
        serverAddress: http://prometheus-operated.monitoring.svc:9090
        query: max(mg_queue_depth{job="mgserve"}) + sum(mg_workers_busy{job="mgserve"})
        threshold: "2"
