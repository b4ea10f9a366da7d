# Prometheus for PointCull: scrapes every pointcull-server replica's /metrics (port 9464).
# With docker-compose the service name "classifier" resolves to all its replicas, so new replicas
# are scraped without editing this file; in Kubernetes use deploy/k8s (pod discovery) instead.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

scrape_configs:
  - job_name: pointcull
    metrics_path: /metrics
    dns_sd_configs:
      - names: [classifier]
        type: A
        port: 9464
        refresh_interval: 15s
