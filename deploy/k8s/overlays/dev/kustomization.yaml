# One replica for trying PointCull out: text logs with a line per frame, no autoscaling floor.
# kubectl apply -k deploy/k8s/overlays/dev
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: pointcull-dev
bases:
  - ../../base
patchesStrategicMerge:
  - settings.yaml
  - replicas.yaml
