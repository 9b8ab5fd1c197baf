# The job store of the single replica: jobs.db (SQLite WAL), jobs/<id>/ and
# cache/. ReadWriteOnce: SQLite needs one writer on a local-semantics volume.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mgserve-data
  labels:
    app.kubernetes.io/name: mgserve
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 50Gi
