# An example production overlay: its own namespace, a pinned image,
# authentication with tokens from a Secret, one allowed browser origin, a
# per-client rate limit behind the ingress, and room to scale to 20.
#   kubectl create namespace vibration
#   kubectl -n vibration create secret generic vibration-service-tokens \
#     --from-file=tokens=./tokens     # one token per line
#   kubectl apply -k deploy/kubernetes/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: vibration
resources:
  - ../../base
images:
  - name: vibration-service
    newName: ghcr.io/example/vibration-service
    newTag: "0.1.0"
replicas:
  - name: vibration-service
    count: 3
patches:
  - path: deployment.yaml
  - target:
      kind: HorizontalPodAutoscaler
      name: vibration-service
    patch: |-
      - op: replace
        path: /spec/maxReplicas
        value: 20
