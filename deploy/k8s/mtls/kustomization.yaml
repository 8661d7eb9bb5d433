# The serving stack with mutual TLS on the gRPC port:
#   kubectl apply -k deploy/k8s/mtls
# It needs the Secret vte-tls (tls.crt, tls.key, ca.crt; deploy/README.md says
# how to make one). Two changes to deploy/k8s: the server config gains its
# tls block (server.pbtxt here: deploy/server.pbtxt with the block enabled),
# and the kubelet's gRPC probes, which cannot present a client certificate,
# become exec probes of vte-client against the plaintext admin listener
# (127.0.0.1 inside the pod, never exposed).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../
configMapGenerator:
  - name: vte-server-config
    behavior: replace
    files:
      - server.pbtxt
generatorOptions:
  disableNameSuffixHash: true
patches:
  - path: exec-probes.yaml
