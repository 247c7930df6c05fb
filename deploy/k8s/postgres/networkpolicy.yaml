# The database admits connections only from the tof-server pods, on its
# port, and opens none itself. Kubelet's exec probes (pg_isready inside the
# container) are not network traffic.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: tof-postgres
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-postgres
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: tof-postgres
  policyTypes:
    - Ingress
    - Egress
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: tof-server
      ports:
        - port: 5432
          protocol: TCP
  egress: []
