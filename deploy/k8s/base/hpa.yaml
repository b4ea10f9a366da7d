# Replicas follow CPU (frames are CPU-bound). With prometheus-adapter exposing
# pointcull_sessions_active as a pods metric, add the commented metric to cap sessions per pod.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: pointcull-classifier
spec:
  scaleTargetRef: {apiVersion: apps/v1, kind: Deployment, name: pointcull-classifier}
  minReplicas: 3
  maxReplicas: 50
  metrics:
    - type: Resource
      resource:
        name: cpu
        target: {type: Utilization, averageUtilization: 70}
    # - type: Pods
    #   pods:
    #     metric: {name: pointcull_sessions_active}
    #     target: {type: AverageValue, averageValue: "200"}
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - {type: Pods, value: 1, periodSeconds: 60}
