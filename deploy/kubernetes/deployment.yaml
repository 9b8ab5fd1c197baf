# One mgserver replica with its own SQLite job store on the mgserve-data PVC.
# Recreate, not RollingUpdate: two pods must never open the same jobs.db; the
# old pod drains or checkpoints on SIGTERM within the grace period, and the new
# one resumes queued and checkpointed jobs from the store.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  replicas: 1
  strategy:
    type: Recreate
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
      # mgserver never talks to the Kubernetes API: no token in the pod.
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: mgserver
          # The tag (never latest) comes from kustomization.yaml's images:.
          image: mgserve
          imagePullPolicy: IfNotPresent
          # Appended to the image's entry point (mgserver --listen 0.0.0.0:50051
          # --metrics-listen 0.0.0.0:9464 --data /data --model /models).
          args: ["--config", "/etc/mgserve/config/mgserver.conf"]
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9464
          # The process is up (HTTP server answers); allows a slow model load.
          startupProbe:
            httpGet:
              path: /healthz
              port: metrics
            periodSeconds: 5
            failureThreshold: 60
          # grpc.health.v1 on the API port (service ""): restarts a wedged server.
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 20
            timeoutSeconds: 5
            failureThreshold: 3
          # 200 only while serving: takes the pod out of the Service otherwise.
          readinessProbe:
            httpGet:
              path: /readyz
              port: metrics
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Memory request = limit: the allocator keeps its peak, so a pod
          # scheduled on its request alone would later be OOM-killed or evict
          # its neighbours.
          resources:
            requests:
              cpu: "4"
              memory: 8Gi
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
        - name: data
          persistentVolumeClaim:
            claimName: mgserve-data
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
