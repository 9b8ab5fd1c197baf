# Bearer tokens, one "TOKEN TENANT" pair per line (each token is a tenant).
# The value below is a placeholder: replace it before deploying, e.g.
#   kubectl create secret generic mgserve-tokens --from-file=tokens=./tokens \
#     --dry-run=client -o yaml | kubectl apply -f -
apiVersion: v1
kind: Secret
metadata:
  name: mgserve-tokens
  labels:
    app.kubernetes.io/name: mgserve
type: Opaque
stringData:
  tokens: |
    REPLACE-ME-WITH-A-LONG-RANDOM-TOKEN tenant-a
