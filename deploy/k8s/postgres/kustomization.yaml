# The example PostgreSQL 15 for the calibration store: one StatefulSet pod
# with its own ReadWriteOnce volume, a headless Service, and a NetworkPolicy
# that admits only the tof-server pods. Included by ../kustomization.yaml;
# with an external database, drop it there (deploy/README.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: tof
resources:
  - statefulset.yaml
  - service.yaml
  - networkpolicy.yaml
