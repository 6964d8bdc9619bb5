apiVersion: v1
kind: Service
metadata:
  name: vibration-service
spec:
  type: ClusterIP
  selector: {}
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP
    - name: metrics
      port: 9090
      targetPort: metrics
      protocol: TCP
