# Headless Service: no virtual IP; DNS returns one A record per ready pod, so
# a gRPC client given `dns:///tof-server.tof.svc.cluster.local:50051` with the
# round_robin load-balancing policy opens a sub-channel to every replica and
# spreads streams across them (client-side load balancing). A ClusterIP
# Service would pin each long-lived HTTP/2 connection, and so every stream of
# a client, to one pod. See deploy/README.md for Envoy as the alternative.
apiVersion: v1
kind: Service
metadata:
  name: tof-server
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  clusterIP: None
  publishNotReadyAddresses: false   # only pods whose readiness probe passes
  selector:
    app.kubernetes.io/name: tof-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
      appProtocol: http
