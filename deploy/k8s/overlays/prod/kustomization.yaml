# The fleet: JSON logs for the collector, the model ConfigMap watched (a `kubectl create configmap
# pointcull-model --from-file=model=my.model -o yaml --dry-run=client | kubectl apply -f -` reaches
# every replica without a restart), the release's image tag pinned.
# kubectl apply -k deploy/k8s/overlays/prod
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: pointcull
bases:
  - ../../base
images:
  - name: pointcull-server
    newTag: "0.2.0"
patchesStrategicMerge:
  - settings.yaml
