# Strategic-merge patch of deploy/k8s/deployment.yaml: the probes ask
# grpc.health.v1 over the admin listener (admin_address of server.pbtxt)
# with vte-client, since the gRPC port now requires a client certificate.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vte-server
spec:
  template:
    spec:
      containers:
        - name: vte-server
          startupProbe:
            grpc: null
            exec:
              command: ["vte-client", "health", "--server", "127.0.0.1:8502", "--timeout", "2"]
            timeoutSeconds: 3
          readinessProbe:
            grpc: null
            exec:
              command: ["vte-client", "health", "--server", "127.0.0.1:8502",
                        "--service", "vte.v1.VteService", "--timeout", "2"]
            timeoutSeconds: 3
          livenessProbe:
            grpc: null
            exec:
              command: ["vte-client", "health", "--server", "127.0.0.1:8502", "--timeout", "4"]
