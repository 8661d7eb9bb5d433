# The server config (deploy/server.pbtxt, verbatim; tests/deploy checks that
# they agree). Mounted at /etc/vte; vte-server reads it once at start-up, so
# a change rolls out with `kubectl rollout restart deployment/vte-server`.
apiVersion: v1
kind: ConfigMap
metadata:
  name: vte-server-config
  labels:
    app.kubernetes.io/name: vte-server
    app.kubernetes.io/part-of: vte
data:
  server.pbtxt: |
    # vte-server configuration (vte.v1.ServerConfig, see
    # proto/vte/v1/server_config.proto for every field and its default).
    # Run from the repository root: vte-server --config deploy/server.pbtxt

    listen_address: "0.0.0.0:8500"    # gRPC
    metrics_address: "0.0.0.0:8501"   # Prometheus /metrics
    model_repository: "models"        # models.pbtxt + <model>/<version>/
    poll_interval_seconds: 1          # new versions are picked up within a second

    # ReloadModels is answered here only (and to admin_identities below):
    # plaintext, local callers only (kubectl exec / port-forward reach it).
    admin_address: "127.0.0.1:8502"

    # TLS on listen_address: uncomment with the Secret vte-tls mounted at
    # /etc/vte/tls (deploy/k8s/deployment.yaml). The files are re-read when the
    # Secret is updated; a bad update is logged and the current certificate kept.
    # With require_client_cert, clients need a certificate issued by ca.crt
    # (mutual TLS), and the kubelet's gRPC probes (plaintext) must become exec
    # probes: vte-client health --server 127.0.0.1:8502.
    # tls {
    #   cert_file: "/etc/vte/tls/tls.crt"
    #   key_file: "/etc/vte/tls/tls.key"
    #   client_ca_file: "/etc/vte/tls/ca.crt"
    #   require_client_cert: true
    # }
    # Client certificates that may call ReloadModels over mutual TLS: the
    # subject in RFC 2253 form or a subjectAltName value.
    # admin_identities: "CN=vte-deployer,O=vte"

    # One worker per core, one libtorch thread each (no over-subscription).
    worker_threads: 2
    torch_threads_per_worker: 1

    # Off: the lowest latency at low load. With enabled: true and a zero delay,
    # calls that queue up behind busy workers are merged into one forward pass.
    batching {
      enabled: false
      max_batch_size: 64
      max_queue_delay_micros: 0
    }

    limits {
      max_message_bytes: 67108864     # 64 MiB (gRPC's default is 4 MiB)
      max_steps_per_trajectory: 1000
      max_trajectories_per_call: 256
      max_states_per_call: 4096
      max_total_steps_per_call: 262144
      queue_size: 256
    }

    # On SIGTERM: NOT_SERVING for 2 s while still answering (probes and
    # balancers move away), then calls in flight get the rest of the 10 s.
    drain_notice_seconds: 2
    shutdown_grace_seconds: 10
    error_logs_per_second: 10
