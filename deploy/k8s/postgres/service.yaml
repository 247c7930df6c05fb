# Headless Service governing the StatefulSet: `tof-postgres.tof.svc` resolves
# to the ready database pod (`tof-postgres-0.tof-postgres.tof.svc` names it
# directly). The DSN in the Secret tof-calibration-store names this host and
# port.
apiVersion: v1
kind: Service
metadata:
  name: tof-postgres
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-postgres
    app.kubernetes.io/component: calibration-store
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: tof-postgres
  ports:
    - name: postgres
      port: 5432
      targetPort: postgres
      protocol: TCP
      appProtocol: postgresql
