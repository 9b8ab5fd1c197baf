# Loads every dashboard JSON in the folder compose.yaml mounts from
# deploy/grafana/dashboards.
apiVersion: 1
providers:
  - name: mgserve
    folder: mgserve
    type: file
    disableDeletion: true
    allowUiUpdates: false
    options:
      path: /etc/grafana/dashboards
