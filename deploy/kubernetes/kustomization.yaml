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
  - pdb.yaml
  - networkpolicy.yaml
# The image deployment.yaml runs: pin a release tag (or a digest), never
# latest, so every pod of a rollout runs the same build.
images:
  - name: mgserve
    newName: mgserve
    newTag: "0.1.0"
