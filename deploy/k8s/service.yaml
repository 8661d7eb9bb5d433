# Headless: DNS returns every ready pod's address, and clients balance
# themselves (gRPC keeps one long-lived HTTP/2 connection, which a
# ClusterIP would pin to one pod). vte-client takes
# dns:///vte-server.<namespace>.svc.cluster.local:8500 and uses round_robin.
apiVersion: v1
kind: Service
metadata:
  name: vte-server
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: vte-server
  ports:
    - name: grpc
      port: 8500
      targetPort: grpc
      appProtocol: grpc
    - name: metrics
      port: 8501
      targetPort: metrics
