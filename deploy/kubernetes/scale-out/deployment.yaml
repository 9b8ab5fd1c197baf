# Scale-out: N stateless mgserver replicas on one PostgreSQL job store
# (postgres.yaml, or a managed database: change the URL in
# secret-postgres.yaml) and one ReadWriteMany job-file volume
# (pvc-data-shared.yaml). Any replica serves any job; workers claim jobs from
# the shared queue under leases, and a job whose replica dies resumes on
# another from its checkpoint (docs/deploy.md, "Scale-out").
#   kubectl apply -f deploy/kubernetes/configmap.yaml \
#     -f deploy/kubernetes/secret.yaml -f deploy/kubernetes/pvc-models.yaml \
#     -f deploy/kubernetes/service.yaml \
#     -f deploy/kubernetes/networkpolicy.yaml
#   kubectl apply -k deploy/kubernetes/scale-out
# Rolling updates are safe: a terminating pod stops claiming, lets running
# jobs finish for shutdown-grace-seconds and hands the rest back to the
# queue (not counted as crashes), and its readiness turns off at once.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mgserve
  labels:
    app.kubernetes.io/name: mgserve
spec:
  replicas: 3  # the ScaledObject (scaledobject.yaml) adjusts this
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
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
          args: ["--config", "/etc/mgserve/config/mgserver.conf"]
          env:
            # The pod name: unique among live pods, so no two replicas
            # share a name (the store refuses a name a live replica holds).
            - name: MG_REPLICA
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: MG_STORE
              valueFrom:
                secretKeyRef:
                  name: mgserve-postgres
                  key: url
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
            claimName: mgserve-data-shared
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
