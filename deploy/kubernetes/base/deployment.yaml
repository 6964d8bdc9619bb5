# Sizing (docs/OPERATIONS.md, "Sizing"): one worker process per CPU of the
# limit (VIBRATION_WORKERS from limits.cpu, so each worker gets one BLAS
# thread), each allowed VIBRATION_MEMORY_BUDGET_BYTES, and a memory limit of
# workers x budget + 256 MiB for the server and the idle workers.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vibration-service
spec:
  replicas: 2
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels: {}
  template:
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # above VIBRATION_DRAIN_SECS (5 s) + VIBRATION_SHUTDOWN_GRACE_SECS (20 s)
      terminationGracePeriodSeconds: 35
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        runAsGroup: 65532
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: vibration-service
          image: vibration-service
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: metrics
              containerPort: 9090
              protocol: TCP
          env:
            - name: VIBRATION_BIND
              value: "0.0.0.0:8080"
            - name: VIBRATION_METRICS_BIND
              value: "0.0.0.0:9090"
            - name: VIBRATION_WORKERS
              valueFrom:
                resourceFieldRef:
                  containerName: vibration-service
                  resource: limits.cpu
                  divisor: "1"
            - name: VIBRATION_MEMORY_BUDGET_BYTES
              value: "1073741824"
            # the endpoints drop the pod while it still serves (no preStop
            # hook needed: the image has no shell or sleep)
            - name: VIBRATION_DRAIN_SECS
              value: "5"
            - name: VIBRATION_SHUTDOWN_GRACE_SECS
              value: "20"
            - name: VIBRATION_LOG_FORMAT
              value: json
            - name: VIBRATION_CORS_ORIGINS
              value: ""
          resources:
            requests:
              cpu: "1"
              memory: 2304Mi
            limits:
              cpu: "2"
              memory: 2304Mi
          startupProbe:
            httpGet:
              path: /health
              port: http
            periodSeconds: 1
            failureThreshold: 30
          livenessProbe:
            httpGet:
              path: /health
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /ready
              port: http
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 1
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
