# Grafana data source provisioning: the compose file's Prometheus.
apiVersion: 1
datasources:
  - name: Prometheus
    uid: tof-prometheus
    type: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    editable: false
    jsonData:
      timeInterval: 5s   # the scrape interval in prometheus/prometheus.yml
