# The model directory (generator weights, latents, VGG weights), shared by all
# replicas and mounted read-only. Needs a storage class that offers
# ReadOnlyMany (NFS, CephFS, a cloud file store); fill it once, e.g. from a
# one-off pod that mounts it read-write (docs/deploy.md).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mgserve-models
  labels:
    app.kubernetes.io/name: mgserve
spec:
  accessModes: ["ReadOnlyMany"]
  resources:
    requests:
      storage: 5Gi
