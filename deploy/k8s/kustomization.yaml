# The serving stack: kubectl apply -k deploy/k8s
# (the embedding Job and its volume are applied separately, see
# deploy/README.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - networkpolicy.yaml
  - pdb.yaml
