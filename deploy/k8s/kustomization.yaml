# kubectl apply -k deploy/k8s     (after creating the Secrets, see
# secrets.example.yaml); overlays/mtls turns on TLS with client certificates.
# `postgres` is the example database of the calibration store; with an
# external PostgreSQL, remove that line, put the database's DSN into the
# Secret tof-calibration-store and point networkpolicy.yaml's egress rule at
# it (deploy/README.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: tof
resources:
  - namespace.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml
  - postgres
images:
  - name: tof-server
    newName: registry.example.com/tof/tof-server
    newTag: 0.1.0
  - name: tof-postgres
    newName: registry.example.com/tof/tof-postgres
    newTag: "15"
