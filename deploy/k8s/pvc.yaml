# Calibration store shared by every replica. ReadWriteMany needs a storage
# class that supports it (NFS, CephFS, EFS, Azure Files, Filestore...); set
# storageClassName for your cluster. With a ReadWriteOnce class, run one
# replica or give each replica its own store and push calibrations to each
# through the Calibration RPCs (deploy/README.md).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: tof-calibrations
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 1Gi
  # storageClassName: nfs-client
