# Grafana dashboard provisioning: loads every JSON file in the mounted
# dashboards folder (deploy/grafana/dashboards in the compose file).
apiVersion: 1
providers:
  - name: tof
    orgId: 1
    folder: iToF reconstruction
    type: file
    disableDeletion: true
    allowUiUpdates: false
    updateIntervalSeconds: 30
    options:
      path: /var/lib/grafana/dashboards
      foldersFromFilesStructure: false
