# Loads the dashboards in /var/lib/grafana/dashboards (deploy/grafana/dashboards, mounted).
apiVersion: 1
providers:
  - name: pointcull
    folder: PointCull
    type: file
    disableDeletion: true
    allowUiUpdates: false
    options:
      path: /var/lib/grafana/dashboards
