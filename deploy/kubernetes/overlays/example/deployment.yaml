apiVersion: apps/v1
kind: Deployment
metadata:
  name: vibration-service
spec:
  template:
    spec:
      containers:
        - name: vibration-service
          env:
            - name: VIBRATION_AUTH_TOKENS_FILE
              value: /etc/vibration/tokens
            - name: VIBRATION_CORS_ORIGINS
              value: https://app.example.com
            - name: VIBRATION_RATE_LIMIT_PER_SECOND
              value: "50"
            - name: VIBRATION_RATE_LIMIT_CLIENT
              value: forwarded-for
          volumeMounts:
            - name: tokens
              mountPath: /etc/vibration
              readOnly: true
      volumes:
        - name: tokens
          secret:
            secretName: vibration-service-tokens
            defaultMode: 0440
