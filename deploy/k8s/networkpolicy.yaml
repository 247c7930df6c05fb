# Default deny for the server pods, then: gRPC only from pods labelled
# tof.io/client=true in this namespace or in namespaces labelled
# tof.io/clients=true; /metrics only from the `monitoring` namespace; egress
# only to cluster DNS and to the calibration store's PostgreSQL on 5432 (the
# server calls nothing else). Kubelet probes come from the node and are not
# subject to NetworkPolicy on common CNIs. postgres/networkpolicy.yaml is the
# other half: the database admits only these pods.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: tof-server
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: tof-server
  policyTypes:
    - Ingress
    - Egress
  ingress:
    - from:
        - podSelector:
            matchLabels:
              tof.io/client: "true"
        - namespaceSelector:
            matchLabels:
              tof.io/clients: "true"
          podSelector:
            matchLabels:
              tof.io/client: "true"
      ports:
        - port: 50051
          protocol: TCP
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
      ports:
        - port: 9464
          protocol: TCP
  egress:
    - to:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: kube-system
          podSelector:
            matchLabels:
              k8s-app: kube-dns
      ports:
        - port: 53
          protocol: UDP
        - port: 53
          protocol: TCP
    # The example database (postgres/). For an external PostgreSQL, replace
    # `to:` by its address, e.g. `- ipBlock: {cidr: 10.20.0.15/32}`, and the
    # port by its port.
    - to:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: tof-postgres
      ports:
        - port: 5432
          protocol: TCP
