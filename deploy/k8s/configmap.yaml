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
    # probes: vte-client health --server 127.0.0.1:8502 (deploy/k8s/mtls is the
    # Kubernetes stack with both changes).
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

    # Each limit bounds something else; together they admit at most 64
    # full-length episodes per call (65536 steps x 24 floats x 4 B ~ 6.3 MiB for
    # Walker2d), well inside the message limit.
    limits {
      max_message_bytes: 67108864     # 64 MiB: transport memory per call, before any other check (gRPC's default is 4 MiB)
      max_steps_per_trajectory: 1000  # one trajectory's sequence length (the shipped environments' episode limit)
      max_trajectories_per_call: 256  # one forward pass's batch, and the response size
      max_states_per_call: 4096       # one Act forward pass's batch
      max_total_steps_per_call: 65536 # the encoder's work per call (below 256 x 1000, so it binds)
      queue_size: 256                 # calls waiting for a worker; more are shed
    }

    # StreamEmbed: a stream that sends no first message within 5 s, or nothing
    # for 60 s, is closed; one client address holds at most 16 of the 64 slots.
    streaming {
      max_streams: 64
      max_streams_per_peer: 16
      first_message_timeout_seconds: 5
      idle_timeout_seconds: 60
    }

    # After a reload, the replaced version answers calls pinned to it for 60 s.
    retain_previous_seconds: 60

    # On SIGTERM: NOT_SERVING for 2 s while still answering (probes and
    # balancers move away), then calls in flight get the rest of the 10 s; the
    # process exits at most 1 s later, whatever is still computing.
    drain_notice_seconds: 2
    shutdown_grace_seconds: 10
    error_logs_per_second: 10
