# Scale-out: N mgserver replicas, each with its own job store (a PVC per
# replica from volumeClaimTemplates), all sharing the read-only model PVC, the
# config and the tokens. Use instead of deployment.yaml and pvc-data.yaml:
#   kubectl apply -f deploy/kubernetes/configmap.yaml \
#     -f deploy/kubernetes/secret.yaml -f deploy/kubernetes/pvc-models.yaml \
#     -f deploy/kubernetes/service.yaml -f deploy/kubernetes/scale-out/statefulset.yaml
# A job lives on the replica that accepted it: reach that replica again through
# the Service's client-IP affinity or its own name from the headless Service,
# mgserve-<ordinal>.mgserve-replicas:50051 (docs/deploy.md).
apiVersion: v1
kind: Service
metadata:
  name: mgserve-replicas
  labels:
    app.kubernetes.io/name: mgserve
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: mgserve
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: kubernetes.io/h2c
    - name: metrics
      port: 9464
      targetPort: metrics
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  serviceName: mgserve-replicas
  replicas: 3
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: mgserve
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mgserve
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 120
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: mgserver
          image: mgserve:latest
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/mgserve/config/mgserver.conf"]
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9464
          startupProbe:
            httpGet:
              path: /healthz
              port: metrics
            periodSeconds: 5
            failureThreshold: 60
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 20
            timeoutSeconds: 5
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: metrics
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
            limits:
              cpu: "4"
              memory: 8Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
            - name: models
              mountPath: /models
              readOnly: true
            - name: config
              mountPath: /etc/mgserve/config
              readOnly: true
            - name: tokens
              mountPath: /etc/mgserve/tokens
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: models
          persistentVolumeClaim:
            claimName: mgserve-models
            readOnly: true
        - name: config
          configMap:
            name: mgserve-config
        - name: tokens
          secret:
            secretName: mgserve-tokens
            defaultMode: 0440
        - name: tmp
          emptyDir:
            sizeLimit: 1Gi
  volumeClaimTemplates:
    - metadata:
        name: data
        labels:
          app.kubernetes.io/name: mgserve
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 50Gi
