# Ingress to mgserve: the gRPC API from anywhere (clients, the ingress
# controller), the metrics port only from Prometheus. Everything else,
# including /metrics from other pods, is refused.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: mgserve
  policyTypes: ["Ingress"]
  ingress:
    - ports:
        - protocol: TCP
          port: 50051
    - from:
        - namespaceSelector: {}
          podSelector:
            matchLabels:
              app.kubernetes.io/name: prometheus
      ports:
        - protocol: TCP
          port: 9464
