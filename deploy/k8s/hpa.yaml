# Scales the Deployment on CPU: reconstruction is CPU bound (the worker pool
# uses every core the pod is given), so CPU utilisation against the request
# tracks frames/s per replica. Slow scale-down: existing gRPC streams stay on
# their pod, so removing pods churns clients.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: tof-server
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: tof-server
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
    scaleUp:
      stabilizationWindowSeconds: 30
      policies:
        - type: Pods
          value: 2
          periodSeconds: 60
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 120
