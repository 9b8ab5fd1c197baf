# mgserve on a GPU node: the single-replica manifests (deploy/kubernetes), running
# the CUDA image (the Dockerfile's runtime-cuda target, which sets
# MG_DEVICE=cuda) with one GPU from the NVIDIA device plugin:
#   kubectl apply -k deploy/kubernetes-gpu
# (a sibling, not a subfolder: kustomize refuses an overlay inside its base).
# Workers share the pod's GPUs; docs/deploy.md ("GPU nodes") says how many
# fit.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../kubernetes
patches:
  - target:
      kind: Deployment
      name: mgserve
    patch: |-
      # Extended resources are never overcommitted: request = limit.
      - op: add
        path: /spec/template/spec/containers/0/resources/limits/nvidia.com~1gpu
        value: 1
      - op: add
        path: /spec/template/spec/containers/0/resources/requests/nvidia.com~1gpu
        value: 1
      # GPU nodes are usually tainted so that only GPU pods land there.
      - op: add
        path: /spec/template/spec/tolerations
        value:
          - key: nvidia.com/gpu
            operator: Exists
            effect: NoSchedule
images:
  - name: mgserve
    newName: mgserve
    newTag: "0.1.0-cuda"
