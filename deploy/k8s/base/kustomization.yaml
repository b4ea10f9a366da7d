# The manifests every environment shares; overlays/dev and overlays/prod adjust them.
# Written for kustomize v2 (kubectl 1.20, Debian 12's kubernetes-client) and later.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - ingress.yaml
