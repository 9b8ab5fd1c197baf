# Ingress to the bundled PostgreSQL: only the mgserve replicas may connect.
# The replicas' own policy (gRPC from anywhere, metrics from Prometheus) is
# deploy/kubernetes/networkpolicy.yaml, shared with the single replica.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mgserve-postgres
  labels:
    app.kubernetes.io/name: mgserve-postgres
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: mgserve-postgres
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: mgserve
      ports:
        - protocol: TCP
          port: 5432
