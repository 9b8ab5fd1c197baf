# Scale-out mgserve (deployment.yaml says what to apply first: the
# ConfigMap, Secret, model claim, Service and NetworkPolicy it shares with
# the single-replica manifests in the folder above):
#   kubectl apply -k deploy/kubernetes/scale-out
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: mgserve
resources:
  - secret-postgres.yaml
  - pvc-data-shared.yaml
  - postgres.yaml
  - deployment.yaml
  - service-headless.yaml
  - pdb.yaml
  - networkpolicy.yaml
  - scaledobject.yaml
# Pinned images: a release tag (or a digest), never latest, so every pod
# of a rollout runs the same build and a database restart the same server.
images:
  - name: mgserve
    newName: mgserve
    newTag: "0.1.0"
  - name: postgres
    newName: postgres
    newTag: "15.10-bookworm"
