# mgserver --config file: "key = value" lines, keys are the flag names.
# listen, metrics-listen, data and model are not set here: the image's entry
# point passes them as flags, and flags override the config file.
# workers x threads-per-worker matches the container's CPU limit, and
# shutdown-grace-seconds ends before the pod's terminationGracePeriodSeconds.
apiVersion: v1
kind: ConfigMap
metadata:
  name: mgserve-config
  labels:
    app.kubernetes.io/name: mgserve
data:
  mgserver.conf: |
    tokens = /etc/mgserve/tokens/tokens
    workers = 1
    threads-per-worker = 4
    queue-limit = 64
    max-images = 64
    max-upload-bytes = 536870912
    max-pixels = 50000000
    retention-hours = 168
    shutdown-grace-seconds = 90
    log-json = true
