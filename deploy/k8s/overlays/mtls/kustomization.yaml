# TLS with client certificates on the gRPC port:
#   kubectl apply -k deploy/k8s/overlays/mtls
# Kubelet's native gRPC probes speak plaintext only, so this overlay replaces
# them with exec probes that run the image's `tof-client health` over mTLS
# with a probe client certificate (Secret tof-probe-tls). Assumes one CA
# (ca.crt) signs the server's and the clients' certificates.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../..
patches:
  - path: deployment-mtls.yaml
    target:
      kind: Deployment
      name: tof-server
