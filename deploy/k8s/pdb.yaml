# Keep at least one replica through voluntary disruptions (node drains).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: tof-server
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: tof-server
