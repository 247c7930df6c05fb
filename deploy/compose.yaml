# One-machine stack: the reconstruction server, Prometheus scraping it, and
# Grafana with the data source and the dashboard provisioned.
#   docker compose -f deploy/compose.yaml up --build     (or podman-compose)
# Then: gRPC on localhost:50051, metrics on localhost:9464/metrics,
# Prometheus on localhost:9090, Grafana on localhost:3000 (anonymous viewer).
services:
  tof-server:
    build:
      context: ..                 # the repository root
      dockerfile: deploy/Dockerfile
      args:
        BASE: debian:bookworm-slim
    image: tof-server:latest
    command:
      - --listen=0.0.0.0:50051
      - --metrics-listen=0.0.0.0:9464
      - --calibration-dir=/var/lib/tof/calibrations
      - --log-format=json
      - --grace-period-s=20
    # To require a bearer token, put it in deploy/secrets/tof-token (git-ignored
    # by you) and add: `--token-file=/run/secrets/tof-token` above plus
    # `secrets: [tof-token]` here and a top-level `secrets:` entry.
    ports:
      - "50051:50051"   # gRPC: Reconstruction, Calibration, grpc.health.v1
      - "9464:9464"     # Prometheus /metrics
    volumes:
      - calibrations:/var/lib/tof/calibrations
    healthcheck:
      test: ["CMD", "tof-client", "health", "--target", "127.0.0.1:50051"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 5s
    stop_signal: SIGTERM
    stop_grace_period: 30s     # longer than --grace-period-s
    restart: unless-stopped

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
      - tof-server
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
  calibrations:
  prometheus-data:
  grafana-data:
