# Voluntary disruptions (node drains, cluster upgrades) evict one vte-server
# pod at a time: with at least 2 replicas (the Deployment and the HPA's
# minimum) one keeps serving, and at 8 the capacity drops by one pod only.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: vte-server
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: vte-server
