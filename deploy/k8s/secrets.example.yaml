# The Secrets the Deployment and the example database read. NOT part of
# kustomization.yaml: create them from real material instead of applying
# placeholders, e.g.
#   kubectl -n tof create secret generic tof-server-token --from-file=token=./token
#   kubectl -n tof create secret generic tof-server-tls \
#     --from-file=tls.crt=server.crt --from-file=tls.key=server.key \
#     --from-file=ca.crt=client-ca.crt
# The calibration store (files, so that no password is on a command line):
#   umask 077; openssl rand -hex 24 > pg-password
#   printf 'host=tof-postgres.tof.svc port=5432 dbname=tof user=tof password=%s sslmode=prefer connect_timeout=5\n' \
#     "$(cat pg-password)" > dsn
#   kubectl -n tof create secret generic tof-postgres --from-file=password=pg-password
#   kubectl -n tof create secret generic tof-calibration-store --from-file=dsn=dsn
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
---
# The calibration store, mounted at /etc/tof/calibration-store and read by
# tof-server through --calibration-store-file: the file `dsn` holds the whole
# libpq connection string, password included (URI form works too:
# postgresql://tof:PASSWORD@tof-postgres.tof.svc:5432/tof?sslmode=prefer).
# With the example database, host and port are its Service's, user and
# dbname its POSTGRES_USER and POSTGRES_DB, the password that of tof-postgres.
# With an external database, its own DSN, with TLS verified:
#   host=db.example.com port=5432 dbname=tof user=tof password=... \
#     sslmode=verify-full sslrootcert=/etc/tof/calibration-store/ca.crt
# and its CA certificate as the optional key `ca.crt` (every key of this
# Secret becomes a file beside `dsn`; for a certificate from a public CA,
# sslrootcert=/etc/ssl/certs/ca-certificates.crt is the image's bundle).
apiVersion: v1
kind: Secret
metadata:
  name: tof-calibration-store
  namespace: tof
type: Opaque
stringData:
  dsn: "host=tof-postgres.tof.svc port=5432 dbname=tof user=tof password=<password-of-tof-postgres> sslmode=prefer connect_timeout=5"
---
# Only for the example database (postgres/statefulset.yaml): the superuser
# password, read from a file on the database's first start (initdb). To
# change it later, set it in the database (psql's \password), then update
# this Secret and the DSN above.
apiVersion: v1
kind: Secret
metadata:
  name: tof-postgres
  namespace: tof
type: Opaque
stringData:
  password: "<one line, the same as in the DSN of tof-calibration-store>"
---
# Optional, for the example database: its server certificate. When present,
# the database also offers TLS; the DSN then says sslmode=verify-full and
# sslrootcert=/etc/tof/calibration-store/ca.crt (the CA as key `ca.crt` of
# tof-calibration-store), with host= a name the certificate carries
# (tof-postgres.tof.svc).
apiVersion: v1
kind: Secret
metadata:
  name: tof-postgres-tls
  namespace: tof
type: kubernetes.io/tls
stringData:
  tls.crt: "<PEM certificate for tof-postgres.tof.svc>"
  tls.key: "<PEM private key>"
