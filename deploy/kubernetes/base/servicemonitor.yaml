# A custom resource, so kustomize's labels do not reach its selector: the
# Service's labels are written out (scripts/check-deploy checks they match).
apiVersion: monitoring.coreos.com/v1
kind: ServiceMonitor
metadata:
  name: vibration-service
spec:
  selector:
    matchLabels:
      app.kubernetes.io/name: vibration-service
      app.kubernetes.io/component: api
  endpoints:
    - port: metrics
      path: /metrics
      interval: 15s
