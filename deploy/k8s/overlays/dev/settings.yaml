apiVersion: v1
kind: ConfigMap
metadata:
  name: pointcull-settings
data:
  POINTCULL_LOG_FORMAT: "text"
  POINTCULL_LOG_LEVEL: "debug"
