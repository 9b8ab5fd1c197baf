# Single-replica mgserve: kubectl apply -k deploy/kubernetes
# (scale-out with one store per replica: see scale-out/ and docs/deploy.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: mgserve
resources:
  - configmap.yaml
  - secret.yaml
  - pvc-data.yaml
  - pvc-models.yaml
  - deployment.yaml
  - service.yaml
