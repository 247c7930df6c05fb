# Example PostgreSQL 15 for the calibration store: one pod, its data on a
# ReadWriteOnce volume of its own (no shared file system needed). Image:
# deploy/postgres/Dockerfile (Debian 12's postgresql package); the upstream
# `postgres:15` image takes the same environment, data path and uid 999 and
# can replace it (it ignores POSTGRES_SSL_*: give it `-c ssl=on ...` args).
# The superuser password is the Secret tof-postgres (key `password`), read
# from a file on the first start only (initdb); the same password goes into
# the DSN of the Secret tof-calibration-store (secrets.example.yaml). With the
# optional Secret tof-postgres-tls the server also offers TLS.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: tof-postgres
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-postgres
    app.kubernetes.io/component: calibration-store
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  serviceName: tof-postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: tof-postgres
  updateStrategy:
    type: RollingUpdate
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tof-postgres
        app.kubernetes.io/component: calibration-store
        app.kubernetes.io/part-of: tof-reconstruction
    spec:
      # preStop's fast shutdown gets this long before SIGKILL.
      terminationGracePeriodSeconds: 60
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 999       # the image's `postgres` user
        runAsGroup: 999
        fsGroup: 999         # makes the data volume and the Secret files (0440) readable
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: postgres
          image: tof-postgres:15       # kustomization.yaml `images:` sets the registry
          imagePullPolicy: IfNotPresent
          env:
            - name: POSTGRES_USER
              value: tof
            - name: POSTGRES_DB
              value: tof
            - name: POSTGRES_PASSWORD_FILE
              value: /etc/postgresql/secret/password
            # A subdirectory: a volume's root may hold lost+found.
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
            - name: PGPORT
              value: "5432"
            - name: POSTGRES_SSL_CERT_FILE
              value: /etc/postgresql/tls/tls.crt
            - name: POSTGRES_SSL_KEY_FILE
              value: /etc/postgresql/tls/tls.key
          ports:
            - name: postgres
              containerPort: 5432
              protocol: TCP
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 1Gi
          startupProbe:
            exec:
              command: [pg_isready, -q, -h, 127.0.0.1, -p, "5432"]
            periodSeconds: 2
            failureThreshold: 90
          readinessProbe:
            exec:
              command: [pg_isready, -q, -h, 127.0.0.1, -p, "5432"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 3
          livenessProbe:
            exec:
              command: [pg_isready, -q, -h, 127.0.0.1, -p, "5432"]
            periodSeconds: 15
            timeoutSeconds: 5
            failureThreshold: 4
          lifecycle:
            # SIGTERM is PostgreSQL's smart shutdown, which waits for every
            # client (tof-server keeps its LISTEN connection open): stop fast
            # instead (rolls back open transactions, checkpoints, exits).
            preStop:
              exec:
                command: [sh, -c, 'pg_ctl -D "$PGDATA" -m fast -w -t 50 stop']
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/postgresql/data
            - name: password
              mountPath: /etc/postgresql/secret
              readOnly: true
            - name: tls
              mountPath: /etc/postgresql/tls
              readOnly: true
            - name: run
              mountPath: /var/run/postgresql
            - name: tmp
              mountPath: /tmp
            - name: shm
              mountPath: /dev/shm
      volumes:
        - name: password
          secret:
            secretName: tof-postgres
            defaultMode: 0440
            items:
              - key: password
                path: password
        - name: tls
          secret:
            secretName: tof-postgres-tls
            defaultMode: 0440
            optional: true
        - name: run
          emptyDir:
            sizeLimit: 1Mi
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
        - name: shm
          emptyDir:
            medium: Memory
            sizeLimit: 256Mi
  volumeClaimTemplates:
    - metadata:
        name: data
        labels:
          app.kubernetes.io/name: tof-postgres
          app.kubernetes.io/part-of: tof-reconstruction
      spec:
        accessModes:
          - ReadWriteOnce
        resources:
          requests:
            storage: 5Gi
        # storageClassName: fast-ssd
