# PointCull on one host: classifier replicas behind an nginx gRPC balancer, Prometheus scraping every
# replica, Grafana with the fleet dashboard. From the repository root:
#   docker compose -f deploy/docker-compose.yml up --build        (or docker-compose ...)
# Robots connect to <host>:50051; Prometheus is on :9090, Grafana on :3000 (admin/admin).
# More replicas: docker compose -f deploy/docker-compose.yml up --scale classifier=5
version: "2.4"

services:
  classifier:
    build:
      context: ..
      dockerfile: Dockerfile
    image: pointcull-server:0.2.0
    scale: 3
    # Hardened as in deploy/k8s: read-only root (tmpfs /tmp for model loading), no new
    # privileges, no capabilities.
    read_only: true
    tmpfs:
      - /tmp:size=64m
    security_opt:
      - no-new-privileges:true
    cap_drop:
      - ALL
    environment:
      POINTCULL_LISTEN: 0.0.0.0:50051
      POINTCULL_METRICS_LISTEN: 0.0.0.0:9464
      # Empty: the built-in six-object model; or a file in the models volume, e.g. /models/my.model
      POINTCULL_MODEL: ${POINTCULL_MODEL:-}
      POINTCULL_SHUTDOWN_GRACE: "20"
    volumes:
      - models:/models:ro
    expose:
      - "50051"
      - "9464"
    stop_grace_period: 30s
    restart: unless-stopped

  balancer:
    image: nginx:1.25
    depends_on:
      - classifier
    ports:
      - "50051:8080"
    volumes:
      # The same file the scale test in the test suite runs.
      - ./nginx/pointcull-grpc.conf:/etc/nginx/conf.d/default.conf:ro
    restart: unless-stopped

  prometheus:
    image: prom/prometheus:v2.42.0
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.retention.time=15d
    ports:
      - "9090:9090"
    volumes:
      - ./prometheus/prometheus.yml:/etc/prometheus/prometheus.yml:ro
      - prometheus-data:/prometheus
    restart: unless-stopped

  grafana:
    image: grafana/grafana:10.4.2
    depends_on:
      - prometheus
    ports:
      - "3000:3000"
    environment:
      GF_SECURITY_ADMIN_PASSWORD: ${GRAFANA_ADMIN_PASSWORD:-admin}
      GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH: /var/lib/grafana/dashboards/pointcull.json
    volumes:
      - ./grafana/provisioning:/etc/grafana/provisioning:ro
      - ./grafana/dashboards:/var/lib/grafana/dashboards:ro
      - grafana-data:/var/lib/grafana
    restart: unless-stopped

volumes:
  models: {}
  prometheus-data: {}
  grafana-data: {}
