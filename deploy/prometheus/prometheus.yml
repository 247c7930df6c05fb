# Prometheus configuration for deploy/compose.yaml: scrapes the
# reconstruction server's /metrics (prometheus-cpp exposition) every 5 s.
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
      # Compose service name and the --metrics-listen port.
      - targets: ["tof-server:9464"]
        labels:
          service: tof-reconstruction

  - job_name: prometheus
    static_configs:
      - targets: ["localhost:9090"]
