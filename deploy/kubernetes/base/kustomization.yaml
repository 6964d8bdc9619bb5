# The base: one service, stateless, scaled on CPU. Build it with
#   kubectl kustomize deploy/kubernetes/base
# and adapt it with an overlay (deploy/kubernetes/overlays/example).
# scripts/check-deploy validates both and checks them against the binary.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: vibration-service
      app.kubernetes.io/component: api
    includeSelectors: true
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml
  - servicemonitor.yaml
