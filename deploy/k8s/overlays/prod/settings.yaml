apiVersion: v1
kind: ConfigMap
metadata:
  name: pointcull-settings
data:
  POINTCULL_LOG_FORMAT: "json"
  POINTCULL_LOG_LEVEL: "info"
  # Your model, from the pointcull-model ConfigMap (mounted at /models), checked every 30 s.
  POINTCULL_MODEL: "/models/model"
  POINTCULL_MODEL_WATCH: "30"
