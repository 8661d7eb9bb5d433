# vte-server pods: the image's bundles (models/) as the model repository,
# the config from the ConfigMap, native gRPC probes on grpc.health.v1, TLS
# material from the optional Secret vte-tls. The root filesystem is
# read-only; /tmp is the one writable path.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vte-server
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: vte-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: vte-server
        app.kubernetes.io/part-of: vte
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8501"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM: NOT_SERVING for drain_notice_seconds (2), then up to
      # shutdown_grace_seconds (10) in all for calls in flight
      terminationGracePeriodSeconds: 20
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: vte-server
          image: vte:0.1.0
          imagePullPolicy: IfNotPresent
          workingDir: /opt/vte
          command: ["vte-server"]
          args: ["--config", "/etc/vte/server.pbtxt"]
          ports:
            - name: grpc
              containerPort: 8500
              protocol: TCP
            - name: metrics
              containerPort: 8501
              protocol: TCP
          # bundles load and warm up before the port opens
          startupProbe:
            grpc:
              port: 8500
            periodSeconds: 2
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 8500
              service: vte.v1.VteService
            periodSeconds: 5
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 8500
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          # measured with bench/server_footprint.sh (deploy/README.md): ~200 MiB
          # resident serving three bundles, ~220 MiB under Act/Embed load,
          # peaks near 2 GiB when both workers embed a largest allowed call
          # (256 x 1000 steps); CPU: one core per inference worker
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 3Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/vte
              readOnly: true
            - name: tmp
              mountPath: /tmp
            - name: tls
              mountPath: /etc/vte/tls
              readOnly: true
      volumes:
        - name: config
          configMap:
            name: vte-server-config
        - name: tmp
          emptyDir: {}
        # tls.crt, tls.key and ca.crt for the server config's tls block
        # (deploy/README.md); optional, so a pod starts without the Secret
        # (the directory is then empty) and serves plaintext
        - name: tls
          secret:
            secretName: vte-tls
            optional: true
            defaultMode: 288  # 0440: root:fsGroup, not world-readable
