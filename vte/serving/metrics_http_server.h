// Serves the Prometheus text exposition of a registry over HTTP:
// GET /metrics -> 200 text/plain; version=0.0.4, anything else -> 404.
//
// Our own small server instead of prometheus-cpp's Exposer: the Exposer runs
// on civetweb, whose threads get a fixed small stack that the static TLS of
// libtorch + OpenBLAS + glog no longer fits ("Cannot create threads"), so it
// cannot start inside a torch process. Scrapes are rare and tiny: one thread
// answers them one connection at a time, each with a 2 s I/O timeout.
#ifndef VTE_SERVING_METRICS_HTTP_SERVER_H_
#define VTE_SERVING_METRICS_HTTP_SERVER_H_

#include <prometheus/registry.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace vte::serving {

class MetricsHttpServer {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Listens on "host:port" (port 0 picks a free one; host "0.0.0.0" or
  // "[::]" for every interface). Unavailable naming the address on failure.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry);
  // Stops and joins the thread.
  ~MetricsHttpServer();

  int port() const { return port_; }

  // Use Start.
  MetricsHttpServer(Key, int fd, int port,
                    std::shared_ptr<prometheus::Registry> registry);

 private:
  void Serve();
  void Answer(int connection);

  int fd_;
  int port_;
  std::shared_ptr<prometheus::Registry> registry_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_METRICS_HTTP_SERVER_H_
