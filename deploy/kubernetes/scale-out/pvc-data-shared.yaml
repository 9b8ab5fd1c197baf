# Job files (uploads, checkpoints, results) of every replica: one
# ReadWriteMany volume (NFS, CephFS, EFS, Filestore...), since a job
# accepted by one replica may run on a second and be downloaded from a
# third. The job metadata is in PostgreSQL, not here.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mgserve-data-shared
  labels:
    app.kubernetes.io/name: mgserve
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 200Gi
