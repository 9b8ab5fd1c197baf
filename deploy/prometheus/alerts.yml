# Alert rules for mgserve (loaded by prometheus.yml; unit-tested by
# tests/deploy/alerts_test.yml with promtool test rules).
groups:
  - name: mgserve
    rules:
      - alert: MgServeDown
        expr: up{job="mgserve"} == 0
        for: 5m
        labels:
          severity: critical
        annotations:
          summary: "mgserve {{ $labels.instance }} is not being scraped"
          description: "Prometheus has failed to scrape /metrics on {{ $labels.instance }} for 5 minutes."

      # Half the default queue-limit (64): beyond the limit submissions fail
      # with RESOURCE_EXHAUSTED. Track queue-limit when you change it.
      - alert: MgServeQueueBacklog
        expr: max by (instance) (mg_queue_depth) >= 32
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} has a queue backlog"
          description: "{{ $value }} jobs have been queued for 15 minutes; add workers or replicas before the queue limit rejects submissions."

      # Jobs wait while no worker runs: the scheduler or the workers are stuck.
      - alert: MgServeQueueStalled
        expr: max by (instance) (mg_queue_depth) > 0 and on (instance) max by (instance) (mg_workers_busy) == 0
        for: 10m
        labels:
          severity: critical
        annotations:
          summary: "mgserve {{ $labels.instance }} is not running queued jobs"
          description: "Jobs have been queued for 10 minutes while no worker is busy."

      # Cancelled jobs are the users' choice and count neither way; at least
      # three finished jobs so one early failure does not page.
      - alert: MgServeJobFailureRate
        expr: |
          (
            sum by (instance) (increase(mg_jobs_finished_total{outcome="failed"}[1h]))
          /
            sum by (instance) (increase(mg_jobs_finished_total{outcome=~"succeeded|failed"}[1h]))
          ) > 0.2
          and on (instance)
          sum by (instance) (increase(mg_jobs_finished_total{outcome=~"succeeded|failed"}[1h])) >= 3
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} fails many jobs"
          description: "{{ $value | humanizePercentage }} of the jobs finished in the last hour failed."

      # The optimiser's guard recovers from NaN/Inf steps; repeated events
      # mean unstable inputs or settings worth a look.
      - alert: MgServeNonFiniteEvents
        expr: sum by (instance) (increase(mg_nonfinite_events_total[15m])) > 0
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} hit non-finite optimiser values"
          description: "{{ $value }} non-finite events (NaN or Inf losses or gradients) in the last 15 minutes."
