# The job store's URL (MG_STORE of the replicas) and the password of the
# bundled PostgreSQL (postgres.yaml). Placeholders: replace both before
# deploying, or point url at a managed PostgreSQL.
apiVersion: v1
kind: Secret
metadata:
  name: mgserve-postgres
  labels:
    app.kubernetes.io/name: mgserve-postgres
type: Opaque
stringData:
  password: REPLACE-ME
  url: postgresql://mgserve:REPLACE-ME@mgserve-postgres:5432/mgserve
