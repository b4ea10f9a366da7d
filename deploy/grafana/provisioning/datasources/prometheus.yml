# The Prometheus of deploy/docker-compose.yml as Grafana's default datasource; the dashboard
# refers to it by this uid.
apiVersion: 1
datasources:
  - name: Prometheus
    uid: pointcull-prometheus
    type: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    editable: false
