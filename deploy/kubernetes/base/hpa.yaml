# CPU is what computations use; at 70 % of the request another replica
# starts, well before the queue fills (docs/OPERATIONS.md, "Sizing").
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: vibration-service
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: vibration-service
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
