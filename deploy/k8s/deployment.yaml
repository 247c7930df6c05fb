# The reconstruction server. Each pod is CPU bound and uses every core it is
# given (--workers matches the CPU limit); requests == limits gives the pod
# Guaranteed QoS so frame latency doesn't depend on neighbours. Calibrations
# live in PostgreSQL, shared by every replica: the connection string comes
# from the Secret tof-calibration-store (key `dsn`, password included), read
# through --calibration-store-file; the pods keep no calibration state.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: tof-server
  namespace: tof
  labels:
    app.kubernetes.io/name: tof-server
    app.kubernetes.io/part-of: tof-reconstruction
spec:
  replicas: 2              # the HorizontalPodAutoscaler owns this afterwards
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: tof-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tof-server
        app.kubernetes.io/part-of: tof-reconstruction
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # Longer than --grace-period-s plus the preStop pause.
      terminationGracePeriodSeconds: 40
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001     # the image's `tof` user
        runAsGroup: 10001
        fsGroup: 10001       # group of the Secret files (mode 0440)
        seccompProfile:
          type: RuntimeDefault
      # Spread replicas over machines: one node down costs one replica.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: tof-server
      containers:
        - name: tof-server
          image: tof-server:0.1.0      # kustomization.yaml `images:` sets the registry
          imagePullPolicy: IfNotPresent
          args:
            - --listen=0.0.0.0:50051
            - --metrics-listen=0.0.0.0:9464
            - --calibration-store-file=/etc/tof/calibration-store/dsn
            - --token-file=/etc/tof/token/token
            - --workers=2
            - --max-in-flight=64
            - --grace-period-s=25
            - --log-format=json
            - --log-level=info
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 1Gi
          # Native gRPC probes (Kubernetes >= 1.24) call grpc.health.v1.Health/Check.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            # Let endpoints and client resolvers drop the pod before SIGTERM
            # starts the graceful drain.
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: calibration-store
              mountPath: /etc/tof/calibration-store
              readOnly: true
            - name: token
              mountPath: /etc/tof/token
              readOnly: true
            - name: tls
              mountPath: /etc/tof/tls
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        # Every key becomes a file: `dsn`, and optionally the CA certificate
        # the DSN's sslrootcert= names (e.g. ca.crt).
        - name: calibration-store
          secret:
            secretName: tof-calibration-store
            defaultMode: 0440
        - name: token
          secret:
            secretName: tof-server-token
            defaultMode: 0440
            items:
              - key: token
                path: token
        # Server certificate, key and client CA; used by overlays/mtls.
        - name: tls
          secret:
            secretName: tof-server-tls
            defaultMode: 0440
            optional: true
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
