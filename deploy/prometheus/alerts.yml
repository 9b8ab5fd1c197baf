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

      # MgServeDown needs a target to report 0: when discovery loses every
      # mgserve target (the Deployment deleted or scaled to zero, the pods'
      # labels or annotations changed), up{job="mgserve"} disappears and only
      # absent() notices.
      - alert: MgServeTargetMissing
        expr: absent(up{job="mgserve"})
        for: 5m
        labels:
          severity: critical
        annotations:
          summary: "no mgserve target is being scraped"
          description: "Prometheus has had no mgserve scrape target for 5 minutes: the service is gone or no longer discovered."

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

      # Latency SLO of the calls a client waits on (watches, uploads and
      # downloads stream for minutes and are left out): p99 under 1 s.
      - alert: MgServeRpcLatencySlo
        expr: |
          histogram_quantile(0.99,
            sum by (instance, le) (rate(grpc_server_handling_seconds_bucket{grpc_method=~"GetJob|ListJobs|CancelJob|DeleteJob|GetServerInfo"}[5m]))
          ) > 1
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} answers slowly"
          description: "The 99th percentile of unary gRPC calls on {{ $labels.instance }} has been above 1 s for 10 minutes."

      # Jobs wait for a worker longer than half an hour (p90): the queue
      # grows faster than the workers drain it.
      - alert: MgServeQueueWaitHigh
        expr: |
          histogram_quantile(0.9,
            sum by (instance, le) (rate(mg_queue_wait_seconds_bucket[30m]))
          ) > 1800
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} jobs wait long for a worker"
          description: "90 % of the jobs started on {{ $labels.instance }} in the last 30 minutes waited more than 30 minutes; add workers or replicas."

      # The resident size near the cgroup limit: the next large job may be
      # OOM-killed (mg_memory_limit_bytes is 0 without a limit).
      - alert: MgServeMemoryNearLimit
        expr: max by (instance) (process_resident_memory_bytes / (mg_memory_limit_bytes > 0)) > 0.9
        for: 5m
        labels:
          severity: critical
        annotations:
          summary: "mgserve {{ $labels.instance }} is near its memory limit"
          description: "{{ $labels.instance }} has used more than 90 % of its memory limit for 5 minutes."

      - alert: MgServeFileDescriptorsNearLimit
        expr: max by (instance) (process_open_fds / process_max_fds) > 0.8
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "mgserve {{ $labels.instance }} is running out of file descriptors"
          description: "{{ $labels.instance }} has had more than 80 % of its file descriptors open for 10 minutes."
