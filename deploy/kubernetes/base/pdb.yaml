apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: vibration-service
spec:
  maxUnavailable: 1
  selector:
    matchLabels: {}
