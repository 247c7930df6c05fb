# Prometheus configuration for deploy/compose.yaml: scrapes both
# reconstruction server replicas' /metrics (prometheus-cpp exposition) every
# 5 s.
global:
  scrape_interval: 5s
  evaluation_interval: 5s
  external_labels:
    deployment: tof-compose

rule_files:
  - alerts.yml   # relative to this file: mount the folder as /etc/prometheus

scrape_configs:
  - job_name: tof-server
    metrics_path: /metrics
    static_configs:
      # Compose service names and the --metrics-listen port (inside the
      # Compose network every replica listens on 9464).
      - targets: ["tof-server-1:9464", "tof-server-2:9464"]
        labels:
          service: tof-reconstruction

  - job_name: prometheus
    static_configs:
      - targets: ["localhost:9090"]
