# Voluntary disruptions (node drains, upgrades) take one replica at a time;
# its jobs finish or go back to the queue for the others (graceful drain).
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
