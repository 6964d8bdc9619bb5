# In: the API from anywhere in the cluster, the metrics from the monitoring
# namespace only. Out: nothing (the service calls no one, not even DNS).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: vibration-service
spec:
  podSelector:
    matchLabels: {}
  policyTypes: ["Ingress", "Egress"]
  ingress:
    - ports:
        - port: http
          protocol: TCP
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
      ports:
        - port: metrics
          protocol: TCP
  egress: []
