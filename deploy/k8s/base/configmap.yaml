# Settings of every replica (environment variables of pointcull-server; see `pointcull-server --help`).
apiVersion: v1
kind: ConfigMap
metadata:
  name: pointcull-settings
  labels: {app.kubernetes.io/name: pointcull-classifier}
data:
  POINTCULL_LISTEN: "0.0.0.0:50051"
  POINTCULL_METRICS_LISTEN: "0.0.0.0:9464"
  POINTCULL_SHUTDOWN_GRACE: "20"
  POINTCULL_MAX_CONNECTION_AGE: "1800"
  POINTCULL_MAX_CONNECTION_AGE_GRACE: "300"
  POINTCULL_THRESHOLD_INITIAL: "0.02"
  POINTCULL_THRESHOLD_DELTA: "0.002"
  POINTCULL_THRESHOLD_MAX: "0.1"
  # Empty: the model built into the image. For your own, put it in the pointcull-model ConfigMap
  # (kubectl create configmap pointcull-model --from-file=model=my.model) and set /models/model.
  POINTCULL_MODEL: ""
