// Serves the Prometheus text exposition of a registry over HTTP:
// GET /metrics -> 200 text/plain; version=0.0.4, another path -> 404,
// another method -> 405. Every response closes its connection.
//
// Built on libmicrohttpd: a pool of `threads` event-loop threads, each
// serving many connections at once, so that idle or slow clients never
// hold up a scrape. A connection is closed when it has been silent for
// `idle_timeout`, when it is still open `request_deadline` after it was
// accepted (a client that trickles its request head gets no more time than
// that). At most `max_connections` are open at once (libmicrohttpd shares
// them out among the threads); further ones wait in the listen backlog.
//
// Not prometheus-cpp's Exposer: that runs on civetweb, whose Debian build
// gives its threads a fixed 100 KiB stack, smaller than the static TLS of
// libtorch + OpenBLAS + glog (~106 KiB), so glibc refuses to create them
// inside a torch process. libmicrohttpd's threads get the system default
// stack.
//
// Thread-safe: the registry is collected on the pool threads while the
// application updates it.
#ifndef VTE_SERVING_METRICS_HTTP_SERVER_H_
#define VTE_SERVING_METRICS_HTTP_SERVER_H_

#include <prometheus/registry.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

struct MHD_Connection;
struct MHD_Daemon;

namespace vte::serving {

class MetricsHttpServer {
  struct Key {
    explicit Key() = default;
  };

 public:
  struct Limits {
    int threads = 2;
    int max_connections = 64;
    // Whole seconds (libmicrohttpd's resolution), at least 1.
    absl::Duration idle_timeout = absl::Seconds(2);
    absl::Duration request_deadline = absl::Seconds(5);
  };

  // Listens on "host:port" (port 0 picks a free one; host "0.0.0.0" or
  // "[::]" for every interface). InvalidArgument for an address that does
  // not parse or resolve, Unavailable naming the address when it cannot be
  // listened on or the server cannot start.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry, Limits limits);
  // The same with the default Limits.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry);
  // Closes every connection and joins the threads.
  ~MetricsHttpServer();
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  int port() const { return port_; }

  // Use Start.
  MetricsHttpServer(Key, int port,
                    std::shared_ptr<prometheus::Registry> registry,
                    absl::Duration request_deadline);

 private:
  struct OpenConnection {
    int fd;
    absl::Time deadline;
  };

  friend struct MetricsHttpCallbacks;  // libmicrohttpd's, in the .cc

  // Registers an accepted connection (`fd` its socket) or forgets a
  // closed one.
  void Track(MHD_Connection* connection, int fd, bool opened);
  // Shuts down the sockets of connections past their deadline; runs on
  // deadline_thread_ until the destructor.
  void EnforceDeadlines();

  const int port_;
  const std::shared_ptr<prometheus::Registry> registry_;
  const absl::Duration request_deadline_;
  MHD_Daemon* daemon_ = nullptr;

  std::mutex mu_;
  std::condition_variable wake_;
  absl::flat_hash_map<MHD_Connection*, OpenConnection> open_;  // guarded
  bool stopping_ = false;                                      // by mu_
  std::thread deadline_thread_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_METRICS_HTTP_SERVER_H_
