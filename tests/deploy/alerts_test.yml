# promtool test rules tests/deploy/alerts_test.yml: each alert fires on the
# series it is meant for and stays silent on a healthy instance beside it.
rule_files:
  - ../../deploy/prometheus/alerts.yml
evaluation_interval: 1m

tests:
  - interval: 1m
    input_series:
      - series: 'up{job="mgserve", instance="down:9464"}'
        values: '0x10'
      - series: 'up{job="mgserve", instance="ok:9464"}'
        values: '1x10'
    alert_rule_test:
      - eval_time: 4m
        alertname: MgServeDown
        exp_alerts: []
      - eval_time: 6m
        alertname: MgServeDown
        exp_alerts:
          - exp_labels:
              severity: critical
              job: mgserve
              instance: down:9464
            exp_annotations:
              summary: "mgserve down:9464 is not being scraped"
              description: "Prometheus has failed to scrape /metrics on down:9464 for 5 minutes."

  # The only target goes away after 3 minutes: its last sample counts for
  # the 5 minutes of lookback, up{job="mgserve"} is absent from 8m on, and
  # the alert fires once that has lasted 5 minutes.
  - interval: 1m
    input_series:
      - series: 'up{job="mgserve", instance="gone:9464"}'
        values: '1 1 1 _x14'
      - series: 'up{job="other", instance="other:9100"}'
        values: '1x17'
    alert_rule_test:
      - eval_time: 2m
        alertname: MgServeTargetMissing
        exp_alerts: []
      - eval_time: 10m
        alertname: MgServeTargetMissing
        exp_alerts: []
      - eval_time: 14m
        alertname: MgServeTargetMissing
        exp_alerts:
          - exp_labels:
              severity: critical
              job: mgserve
            exp_annotations:
              summary: "no mgserve target is being scraped"
              description: "Prometheus has had no mgserve scrape target for 5 minutes: the service is gone or no longer discovered."

  # 40 queued jobs for 20 minutes against 10: only the first is a backlog,
  # and only once it has lasted the rule's 15 minutes.
  - interval: 1m
    input_series:
      - series: 'mg_queue_depth{job="mgserve", instance="busy:9464"}'
        values: '40x20'
      - series: 'mg_queue_depth{job="mgserve", instance="ok:9464"}'
        values: '10x20'
      - series: 'mg_workers_busy{job="mgserve", instance="busy:9464"}'
        values: '1x20'
      - series: 'mg_workers_busy{job="mgserve", instance="ok:9464"}'
        values: '1x20'
    alert_rule_test:
      - eval_time: 10m
        alertname: MgServeQueueBacklog
        exp_alerts: []
      - eval_time: 16m
        alertname: MgServeQueueBacklog
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: busy:9464
            exp_annotations:
              summary: "mgserve busy:9464 has a queue backlog"
              description: "40 jobs have been queued for 15 minutes; add workers or replicas before the queue limit rejects submissions."
      - eval_time: 16m
        alertname: MgServeQueueStalled
        exp_alerts: []

  # Queued jobs and no busy worker on one instance; the other is working.
  - interval: 1m
    input_series:
      - series: 'mg_queue_depth{job="mgserve", instance="stuck:9464"}'
        values: '3x15'
      - series: 'mg_workers_busy{job="mgserve", instance="stuck:9464"}'
        values: '0x15'
      - series: 'mg_queue_depth{job="mgserve", instance="ok:9464"}'
        values: '3x15'
      - series: 'mg_workers_busy{job="mgserve", instance="ok:9464"}'
        values: '2x15'
    alert_rule_test:
      - eval_time: 12m
        alertname: MgServeQueueStalled
        exp_alerts:
          - exp_labels:
              severity: critical
              instance: stuck:9464
            exp_annotations:
              summary: "mgserve stuck:9464 is not running queued jobs"
              description: "Jobs have been queued for 10 minutes while no worker is busy."

  # One job fails and one succeeds every minute on "flaky" (failure ratio
  # 1/2); "ok" only succeeds; "rare" failed its single job (below the
  # three-job minimum). Cancellations on "ok" must not count as failures.
  - interval: 1m
    input_series:
      - series: 'mg_jobs_finished_total{job="mgserve", instance="flaky:9464", outcome="failed"}'
        values: '0+1x30'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="flaky:9464", outcome="succeeded"}'
        values: '0+1x30'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="ok:9464", outcome="failed"}'
        values: '0x30'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="ok:9464", outcome="succeeded"}'
        values: '0+1x30'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="ok:9464", outcome="cancelled"}'
        values: '0+5x30'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="rare:9464", outcome="failed"}'
        values: '0 1x29'
      - series: 'mg_jobs_finished_total{job="mgserve", instance="rare:9464", outcome="succeeded"}'
        values: '0x30'
    alert_rule_test:
      - eval_time: 25m
        alertname: MgServeJobFailureRate
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: flaky:9464
            exp_annotations:
              summary: "mgserve flaky:9464 fails many jobs"
              description: "50% of the jobs finished in the last hour failed."

  # Three non-finite events at minute 5 on one instance, none on the other;
  # the 15-minute window forgets them by minute 21.
  - interval: 1m
    input_series:
      - series: 'mg_nonfinite_events_total{job="mgserve", instance="unstable:9464"}'
        values: '0x4 3x20'
      - series: 'mg_nonfinite_events_total{job="mgserve", instance="ok:9464"}'
        values: '0x25'
    alert_rule_test:
      - eval_time: 10m
        alertname: MgServeNonFiniteEvents
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: unstable:9464
            exp_annotations:
              summary: "mgserve unstable:9464 hit non-finite optimiser values"
              description: "3 non-finite events (NaN or Inf losses or gradients) in the last 15 minutes."
      - eval_time: 21m
        alertname: MgServeNonFiniteEvents
        exp_alerts: []

  # Unary calls slower than 1 s on one instance (all in the 2.5 s bucket),
  # fast on the other; watches are slow by nature and do not count.
  - interval: 1m
    input_series:
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="slow:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="0.1"}'
        values: '0x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="slow:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="1"}'
        values: '0x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="slow:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="2.5"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="slow:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="+Inf"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="0.1"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="1"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="2.5"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="unary", grpc_service="materialgan.v1.MaterialGan", grpc_method="GetJob", le="+Inf"}'
        values: '0+60x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="server_stream", grpc_service="materialgan.v1.MaterialGan", grpc_method="WatchJob", le="2.5"}'
        values: '0x30'
      - series: 'grpc_server_handling_seconds_bucket{job="mgserve", instance="ok:9464", grpc_type="server_stream", grpc_service="materialgan.v1.MaterialGan", grpc_method="WatchJob", le="+Inf"}'
        values: '0+60x30'
    alert_rule_test:
      - eval_time: 8m
        alertname: MgServeRpcLatencySlo
        exp_alerts: []
      - eval_time: 15m
        alertname: MgServeRpcLatencySlo
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: slow:9464
            exp_annotations:
              summary: "mgserve slow:9464 answers slowly"
              description: "The 99th percentile of unary gRPC calls on slow:9464 has been above 1 s for 10 minutes."

  # Jobs waiting 30-60 minutes on one instance, under a minute on the other.
  - interval: 1m
    input_series:
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="slow:9464", method="materialgan", le="60"}'
        values: '0x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="slow:9464", method="materialgan", le="1800"}'
        values: '0x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="slow:9464", method="materialgan", le="3600"}'
        values: '0+1x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="slow:9464", method="materialgan", le="+Inf"}'
        values: '0+1x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="ok:9464", method="materialgan", le="60"}'
        values: '0+1x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="ok:9464", method="materialgan", le="1800"}'
        values: '0+1x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="ok:9464", method="materialgan", le="3600"}'
        values: '0+1x40'
      - series: 'mg_queue_wait_seconds_bucket{job="mgserve", instance="ok:9464", method="materialgan", le="+Inf"}'
        values: '0+1x40'
    alert_rule_test:
      - eval_time: 10m
        alertname: MgServeQueueWaitHigh
        exp_alerts: []
      - eval_time: 25m
        alertname: MgServeQueueWaitHigh
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: slow:9464
            exp_annotations:
              summary: "mgserve slow:9464 jobs wait long for a worker"
              description: "90 % of the jobs started on slow:9464 in the last 30 minutes waited more than 30 minutes; add workers or replicas."

  # 95 % of the limit on one instance, 30 % on another, and a third with
  # no limit (0) however much it holds.
  - interval: 1m
    input_series:
      - series: 'process_resident_memory_bytes{job="mgserve", instance="full:9464"}'
        values: '950000000x10'
      - series: 'mg_memory_limit_bytes{job="mgserve", instance="full:9464"}'
        values: '1000000000x10'
      - series: 'process_resident_memory_bytes{job="mgserve", instance="ok:9464"}'
        values: '300000000x10'
      - series: 'mg_memory_limit_bytes{job="mgserve", instance="ok:9464"}'
        values: '1000000000x10'
      - series: 'process_resident_memory_bytes{job="mgserve", instance="unlimited:9464"}'
        values: '90000000000x10'
      - series: 'mg_memory_limit_bytes{job="mgserve", instance="unlimited:9464"}'
        values: '0x10'
      - series: 'process_open_fds{job="mgserve", instance="full:9464"}'
        values: '900x15'
      - series: 'process_max_fds{job="mgserve", instance="full:9464"}'
        values: '1024x15'
      - series: 'process_open_fds{job="mgserve", instance="ok:9464"}'
        values: '40x15'
      - series: 'process_max_fds{job="mgserve", instance="ok:9464"}'
        values: '1024x15'
    alert_rule_test:
      - eval_time: 3m
        alertname: MgServeMemoryNearLimit
        exp_alerts: []
      - eval_time: 7m
        alertname: MgServeMemoryNearLimit
        exp_alerts:
          - exp_labels:
              severity: critical
              instance: full:9464
            exp_annotations:
              summary: "mgserve full:9464 is near its memory limit"
              description: "full:9464 has used more than 90 % of its memory limit for 5 minutes."
      - eval_time: 12m
        alertname: MgServeFileDescriptorsNearLimit
        exp_alerts:
          - exp_labels:
              severity: warning
              instance: full:9464
            exp_annotations:
              summary: "mgserve full:9464 is running out of file descriptors"
              description: "full:9464 has had more than 80 % of its file descriptors open for 10 minutes."
