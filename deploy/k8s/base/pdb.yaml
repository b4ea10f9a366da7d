# Voluntary disruptions (node drains, upgrades) take one replica at a time; its sessions drain.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: pointcull-classifier
spec:
  maxUnavailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: pointcull-classifier}
