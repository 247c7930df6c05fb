# The Secrets the Deployment reads. NOT part of kustomization.yaml: create
# them from real material instead of applying placeholders, e.g.
#   kubectl -n tof create secret generic tof-server-token --from-file=token=./token
#   kubectl -n tof create secret generic tof-server-tls \
#     --from-file=tls.crt=server.crt --from-file=tls.key=server.key \
#     --from-file=ca.crt=client-ca.crt
# The shapes below document the names and keys deploy/validate.py checks.
apiVersion: v1
kind: Secret
metadata:
  name: tof-server-token
  namespace: tof
type: Opaque
stringData:
  token: "<bearer token clients send as `authorization: Bearer ...`>"
---
apiVersion: v1
kind: Secret
metadata:
  name: tof-server-tls
  namespace: tof
type: Opaque
stringData:
  tls.crt: "<PEM server certificate chain>"
  tls.key: "<PEM server private key>"
  ca.crt: "<PEM CA that signs client certificates (mTLS)>"
---
# Only for overlays/mtls: the client certificate the exec probes present.
apiVersion: v1
kind: Secret
metadata:
  name: tof-probe-tls
  namespace: tof
type: kubernetes.io/tls
stringData:
  tls.crt: "<PEM client certificate signed by ca.crt>"
  tls.key: "<PEM client private key>"
