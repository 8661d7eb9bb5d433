// vte-server's assembly: metrics endpoint, model repository, inference pool,
// the VteService, the standard health service and server reflection, and
// the drain on shutdown.
//
// Listeners: the data plane on listen_address (plaintext, or TLS from the
// tls block, server_credentials.h) and the admin listener on admin_address
// (local peers only; the one place besides admin_identities where
// ReloadModels is answered, admin_authorization.h). Both serve every
// service of the one gRPC server.
//
// Start-up order: the TLS files are checked, then metrics (so load failures
// are counted), the repository (every model loaded and warmed up before the
// port opens), the workers, then the gRPC server. Health reports SERVING for ""
// and "vte.v1.VteService" once the port is open.
//
// Drain: health turns NOT_SERVING (calls are still accepted for `notice`,
// so that probes and balancers notice), then the server stops accepting
// calls, calls in flight get the rest of `grace` to finish (then they are
// cancelled), and the workers and the repository thread stop.
#ifndef VTE_SERVING_SERVER_H_
#define VTE_SERVING_SERVER_H_

#include <grpcpp/grpcpp.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "vte/serving/inference_pool.h"
#include "vte/serving/metrics.h"
#include "vte/serving/metrics_http_server.h"
#include "vte/serving/model_repository.h"
#include "vte/serving/vte_service_impl.h"
#include "vte/v1/server_config.pb.h"

namespace vte::serving {

// The gRPC service name health reports on.
inline constexpr char kVteServiceName[] = "vte.v1.VteService";

class VteServer {
  struct Key {
    explicit Key() = default;
  };

 public:
  struct Options {
    v1::ServerConfig config;  // WithDefaults applied and validated
    BundleLoader loader;
  };

  // Everything up and serving, or the first error (a bad models.pbtxt, a
  // TLS file that does not check out: InvalidArgument naming the field and
  // the file; an address in use: Unavailable naming the field and address).
  static absl::StatusOr<std::unique_ptr<VteServer>> Start(Options options);

  // Drains with no grace if Drain was not called.
  ~VteServer();

  int grpc_port() const { return grpc_port_; }
  // The admin listener's port; 0 without one or on a Unix socket.
  int admin_port() const { return admin_port_; }
  int metrics_port() const { return metrics_port_; }  // 0: no metrics endpoint
  ModelRepository& repository() { return *repository_; }
  ServingMetrics& metrics() { return *metrics_; }

  // See the file comment. Blocks until done; later calls return at once.
  void Drain(absl::Duration grace,
             absl::Duration notice = absl::ZeroDuration());

  // Use Start.
  VteServer(Key, Options options);

 private:
  Options options_;
  std::unique_ptr<ServingMetrics> metrics_;
  std::unique_ptr<MetricsHttpServer> metrics_http_;
  std::unique_ptr<ModelRepository> repository_;
  std::unique_ptr<InferencePool> pool_;
  std::unique_ptr<VteServiceImpl> service_;
  // (gRPC calls back into these for each new connection, so they outlive
  // server_)
  std::shared_ptr<grpc::ServerCredentials> data_plane_credentials_;
  std::unique_ptr<grpc::Server> server_;
  int grpc_port_ = 0;
  int admin_port_ = 0;
  int metrics_port_ = 0;
  std::once_flag drained_;
};

// What the vte-server binary plugs in: how bundles load and how the torch
// thread pools are sized (kept out of this torch-free library).
struct ServerMainHooks {
  BundleLoader loader;
  std::function<void(int threads)> set_compute_threads;
};

// The whole vte-server program: `--config <file>` plus overrides, signal
// handling (SIGTERM/SIGINT drain, SIGHUP reloads the models, whatever the
// admin listener's settings), and the exit code (0 after a drain, 1 when
// start-up fails, 2 for bad flags). When calls still computing keep the
// drain from finishing within 0.5 s after the grace, it ends the process
// itself, with exit code 0, instead of returning.
int ServerMain(int argc, char** argv, const ServerMainHooks& hooks);

}  // namespace vte::serving

#endif  // VTE_SERVING_SERVER_H_
