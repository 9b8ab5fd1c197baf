# gRPC API and metrics inside the cluster. Client-IP affinity keeps one
# client's uploads and watches on one replica; with scale-out/ any replica
# serves any job, so affinity only spreads load, it is not needed.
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
