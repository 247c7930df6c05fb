# One-machine stack: PostgreSQL (the calibration store), two reconstruction
# server replicas sharing it, Prometheus scraping both, and Grafana with the
# data source and the dashboard provisioned.
#
# The database password comes from TOF_POSTGRES_PASSWORD, which Compose reads
# from deploy/.env (git-ignored by deploy/.gitignore; never commit it) or from
# the shell's environment. Create it once:
#   umask 077; printf 'TOF_POSTGRES_PASSWORD=%s\n' "$(openssl rand -hex 24)" > deploy/.env
#   docker compose -f deploy/compose.yaml up --build     (or podman-compose)
# The password reaches the containers only as environment variables
# (POSTGRES_PASSWORD for the database's first start, PGPASSWORD for libpq in
# tof-server), never as a command-line argument.
# Then: gRPC on localhost:50051 and :50052, metrics on localhost:9464/metrics
# and :9465/metrics, Prometheus on localhost:9090, Grafana on localhost:3000
# (anonymous viewer). The database is reachable only inside the Compose
# network (`docker compose exec postgres psql -U tof tof`).

# What both replicas share: the image, the flags and the wait for the database.
x-tof-server: &tof-server
  build:
    context: ..                 # the repository root
    dockerfile: deploy/Dockerfile
    args:
      BASE: debian:bookworm-slim
  image: tof-server:latest
  command:
    - --listen=0.0.0.0:50051
    - --metrics-listen=0.0.0.0:9464
    # libpq connection URI without a password: libpq takes it from PGPASSWORD.
    # sslmode=prefer: TLS when the database offers it (deploy/postgres/Dockerfile,
    # POSTGRES_SSL_*); with a certificate, use verify-full and sslrootcert=.
    - --calibration-store=postgresql://tof@postgres:5432/tof?sslmode=prefer
    - --log-format=json
    - --grace-period-s=20
  # To require a bearer token, put it in deploy/secrets/tof-token (git-ignored)
  # and add: `--token-file=/run/secrets/tof-token` above plus
  # `secrets: [tof-token]` here and a top-level `secrets:` entry.
  environment:
    PGPASSWORD: ${TOF_POSTGRES_PASSWORD:?set TOF_POSTGRES_PASSWORD in deploy/.env (see compose.yaml)}
  depends_on:
    postgres:
      condition: service_healthy
  healthcheck:
    test: ["CMD", "tof-client", "health", "--target", "127.0.0.1:50051"]
    interval: 10s
    timeout: 3s
    retries: 3
    start_period: 5s
  stop_signal: SIGTERM
  stop_grace_period: 30s     # longer than --grace-period-s
  restart: unless-stopped

services:
  # PostgreSQL 15 from Debian's package on the same Debian 12 base as
  # tof-server (deploy/postgres/Dockerfile). The upstream image is a drop-in
  # alternative with the same environment, data path and uid: replace `build:`
  # and `image:` by `image: postgres:15`.
  postgres:
    build:
      context: ..
      dockerfile: deploy/postgres/Dockerfile
      args:
        BASE: debian:bookworm-slim
    image: tof-postgres:15
    environment:
      POSTGRES_USER: tof
      POSTGRES_DB: tof
      # Used only when the data volume holds no cluster yet; to change the
      # password later: psql's \password tof, then update deploy/.env.
      POSTGRES_PASSWORD: ${TOF_POSTGRES_PASSWORD:?set TOF_POSTGRES_PASSWORD in deploy/.env (see compose.yaml)}
      PGDATA: /var/lib/postgresql/data
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-q", "-h", "127.0.0.1", "-p", "5432", "-U", "tof", "-d", "tof"]
      interval: 5s
      timeout: 3s
      retries: 5
      start_period: 30s
    stop_signal: SIGINT          # fast shutdown: tof-server holds connections open
    stop_grace_period: 30s
    restart: unless-stopped

  tof-server-1:
    <<: *tof-server
    ports:
      - "50051:50051"   # gRPC: Reconstruction, Calibration, grpc.health.v1
      - "9464:9464"     # Prometheus /metrics

  tof-server-2:
    <<: *tof-server
    ports:
      - "50052:50051"
      - "9465:9464"

  prometheus:
    image: prom/prometheus:v2.42.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=7d
      - --web.enable-lifecycle
    ports:
      - "9090:9090"
    volumes:
      - ./prometheus:/etc/prometheus:ro
      - prometheus-data:/prometheus
    depends_on:
      - tof-server-1
      - tof-server-2
    restart: unless-stopped

  grafana:
    image: grafana/grafana-oss:10.4.2
    environment:
      GF_AUTH_ANONYMOUS_ENABLED: "true"
      GF_AUTH_ANONYMOUS_ORG_ROLE: Viewer
      GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH: /var/lib/grafana/dashboards/tof.json
    ports:
      - "3000:3000"
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/dashboards:/var/lib/grafana/dashboards:ro
      - grafana-data:/var/lib/grafana
    depends_on:
      - prometheus
    restart: unless-stopped

volumes:
  postgres-data:
  prometheus-data:
  grafana-data:
