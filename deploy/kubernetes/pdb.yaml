# Voluntary disruptions (node drains, upgrades) may take the pod: it drains
# or checkpoints on SIGTERM and its queued jobs resume on the new pod.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: mgserve
