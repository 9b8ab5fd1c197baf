# Grafana data source for the compose stack: the "prometheus" service of
# deploy/compose.yaml, the default of the dashboard's datasource variable.
apiVersion: 1
datasources:
  - name: Prometheus
    type: prometheus
    uid: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    editable: false
