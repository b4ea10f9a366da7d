apiVersion: apps/v1
kind: Deployment
metadata:
  name: pointcull-classifier
spec:
  replicas: 1
---
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: pointcull-classifier
spec:
  minReplicas: 1
  maxReplicas: 2
