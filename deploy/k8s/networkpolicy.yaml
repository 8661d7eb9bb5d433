# Ingress to vte-server pods: the gRPC port from pods labelled
# vte-client: "true" in the same namespace (the embedding Job carries it),
# the metrics port from Prometheus only (pods labelled
# app.kubernetes.io/name: prometheus in the namespace named monitoring, the
# labels of the Prometheus Helm chart and operator; it finds the pods through
# their prometheus.io/scrape annotations). Nothing else gets in. Egress is
# not restricted. Kubelet probes come from the node, which most network
# plugins let through regardless of policy.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: vte-server
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: vte-server
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              vte-client: "true"
      ports:
        - port: 8500
          protocol: TCP
    # one peer with both selectors: Prometheus pods in that namespace only
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
          podSelector:
            matchLabels:
              app.kubernetes.io/name: prometheus
      ports:
        - port: 8501
          protocol: TCP
