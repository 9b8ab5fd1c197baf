# gRPC API and metrics inside the cluster. Client-IP affinity keeps a client on
# the replica that holds its jobs when several replicas run (scale-out/).
apiVersion: v1
kind: Service
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: mgserve
  sessionAffinity: ClientIP
  sessionAffinityConfig:
    clientIP:
      timeoutSeconds: 86400
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: kubernetes.io/h2c
    - name: metrics
      port: 9464
      targetPort: metrics
