# JSON 6902 patch of the base Deployment (container 0 is tof-server).
- op: add
  path: /spec/template/spec/containers/0/args/-
  value: --tls-cert=/etc/tof/tls/tls.crt
- op: add
  path: /spec/template/spec/containers/0/args/-
  value: --tls-key=/etc/tof/tls/tls.key
- op: add
  path: /spec/template/spec/containers/0/args/-
  value: --tls-client-ca=/etc/tof/tls/ca.crt
- op: replace
  path: /spec/template/spec/volumes/2/secret/optional
  value: false
- op: add
  path: /spec/template/spec/volumes/-
  value:
    name: probe-tls
    secret:
      secretName: tof-probe-tls
      defaultMode: 0440
- op: add
  path: /spec/template/spec/containers/0/volumeMounts/-
  value:
    name: probe-tls
    mountPath: /etc/tof/probe-tls
    readOnly: true
- op: replace
  path: /spec/template/spec/containers/0/startupProbe
  value:
    exec:
      command: [tof-client, health, --target=127.0.0.1:50051,
                --tls-ca=/etc/tof/tls/ca.crt,
                --tls-cert=/etc/tof/probe-tls/tls.crt,
                --tls-key=/etc/tof/probe-tls/tls.key,
                --tls-server-name=tof-server.tof.svc, --deadline-s=2]
    periodSeconds: 2
    failureThreshold: 30
- op: replace
  path: /spec/template/spec/containers/0/readinessProbe
  value:
    exec:
      command: [tof-client, health, --target=127.0.0.1:50051,
                --tls-ca=/etc/tof/tls/ca.crt,
                --tls-cert=/etc/tof/probe-tls/tls.crt,
                --tls-key=/etc/tof/probe-tls/tls.key,
                --tls-server-name=tof-server.tof.svc, --deadline-s=2]
    periodSeconds: 5
    timeoutSeconds: 3
    failureThreshold: 2
- op: replace
  path: /spec/template/spec/containers/0/livenessProbe
  value:
    exec:
      command: [tof-client, health, --target=127.0.0.1:50051,
                --tls-ca=/etc/tof/tls/ca.crt,
                --tls-cert=/etc/tof/probe-tls/tls.crt,
                --tls-key=/etc/tof/probe-tls/tls.key,
                --tls-server-name=tof-server.tof.svc, --deadline-s=2]
    periodSeconds: 10
    timeoutSeconds: 3
    failureThreshold: 3
