# kubectl apply -k deploy/k8s     (after creating the Secrets, see
# secrets.example.yaml); overlays/mtls turns on TLS with client certificates.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: tof
resources:
  - namespace.yaml
  - pvc.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - networkpolicy.yaml
images:
  - name: tof-server
    newName: registry.example.com/tof/tof-server
    newTag: 0.1.0
