# A single PostgreSQL 15 for the job store. mgserver creates and migrates
# its schema itself. For production prefer a managed, replicated database;
# the replicas reconnect after a failover or restart.
apiVersion: v1
kind: Service
metadata:
  name: mgserve-postgres
  labels:
    app.kubernetes.io/name: mgserve-postgres
spec:
  selector:
    app.kubernetes.io/name: mgserve-postgres
  ports:
    - name: postgres
      port: 5432
      targetPort: postgres
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mgserve-postgres
  labels:
    app.kubernetes.io/name: mgserve-postgres
spec:
  serviceName: mgserve-postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: mgserve-postgres
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mgserve-postgres
    spec:
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 999  # the image's postgres user
        runAsGroup: 999
        fsGroup: 999
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: postgres
          # The tag comes from kustomization.yaml's images:.
          image: postgres
          env:
            - name: POSTGRES_USER
              value: mgserve
            - name: POSTGRES_DB
              value: mgserve
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: mgserve-postgres
                  key: password
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          ports:
            - name: postgres
              containerPort: 5432
          readinessProbe:
            exec:
              command: ["pg_isready", "-U", "mgserve", "-d", "mgserve"]
            periodSeconds: 5
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: pgdata
              mountPath: /var/lib/postgresql/data
  volumeClaimTemplates:
    - metadata:
        name: pgdata
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 20Gi
