# ClusterIP service for an L7 gRPC balancer in front (ingress.yaml): it balances streams per request
# over the pods' endpoints.
apiVersion: v1
kind: Service
metadata:
  name: pointcull-classifier
  labels: {app.kubernetes.io/name: pointcull-classifier}
spec:
  type: ClusterIP
  selector: {app.kubernetes.io/name: pointcull-classifier}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
---
# Headless service for clients that balance themselves: gRPC's round_robin over
# dns:///pointcull-classifier-headless:50051 spreads sessions over every ready pod; the servers'
# max connection age makes long-lived clients pick up new pods.
apiVersion: v1
kind: Service
metadata:
  name: pointcull-classifier-headless
  labels: {app.kubernetes.io/name: pointcull-classifier}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: pointcull-classifier}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc, appProtocol: grpc}
