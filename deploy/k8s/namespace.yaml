apiVersion: v1
kind: Namespace
metadata:
  name: tof
  labels:
    app.kubernetes.io/part-of: tof-reconstruction
