# Scales vte-server on CPU (the inference workers are CPU bound): new pods
# join through the headless Service's DNS, which clients re-resolve.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: vte-server
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: vte-server
  minReplicas: 2
  maxReplicas: 8
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
