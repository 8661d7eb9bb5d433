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
// With a TlsCertificateReloader it serves HTTPS (libmicrohttpd on GnuTLS)
// with the reloader's current certificate; the files are looked at every
// `tls_refresh`, and a new certificate that checks out replaces the daemon
// on the same listening socket (connections of the old one are closed; a
// scrape in flight is retried by Prometheus).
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
#include "vte/serving/tls_certificate_reloader.h"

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
    // How often the TLS files are looked at (with a reloader).
    absl::Duration tls_refresh = absl::Seconds(1);
  };

  // Listens on "host:port" (port 0 picks a free one; host "0.0.0.0" or
  // "[::]" for every interface). InvalidArgument for an address that does
  // not parse or resolve, Unavailable naming the address when it cannot be
  // listened on or the server cannot start.
  // With `tls` (may be null: plain HTTP) it serves HTTPS.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry, Limits limits,
      std::shared_ptr<TlsCertificateReloader> tls = nullptr);
  // The same with the default Limits.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(
      const std::string& address,
      std::shared_ptr<prometheus::Registry> registry);
  // Closes every connection and joins the threads.
  ~MetricsHttpServer();
  MetricsHttpServer(const MetricsHttpServer&) = delete;
  MetricsHttpServer& operator=(const MetricsHttpServer&) = delete;

  int port() const { return port_; }
  // The generation of the certificate served (0 without TLS).
  int64_t tls_generation() const;

  // Use Start.
  MetricsHttpServer(Key, int port,
                    std::shared_ptr<prometheus::Registry> registry,
                    Limits limits, std::shared_ptr<TlsCertificateReloader> tls);

 private:
  struct OpenConnection {
    int fd;
    absl::Time deadline;
  };

  friend struct MetricsHttpCallbacks;  // libmicrohttpd's, in the .cc

  // Registers an accepted connection (`fd` its socket) or forgets a
  // closed one.
  void Track(MHD_Connection* connection, int fd, bool opened);
  // Shuts down the sockets of connections past their deadline and, with
  // TLS, looks at the certificate files; runs on deadline_thread_ until the
  // destructor.
  void EnforceDeadlines();
  // A daemon on the listening socket `fd`, serving `material` when set.
  MHD_Daemon* StartDaemon(
      int fd, std::shared_ptr<const TlsCertificateReloader::Material> material);
  // With TLS: a changed certificate gets a new daemon on the same socket.
  void RotateIfChanged();

  const int port_;
  const std::shared_ptr<prometheus::Registry> registry_;
  const Limits limits_;
  const std::shared_ptr<TlsCertificateReloader> tls_;
  mutable std::mutex daemon_mu_;
  MHD_Daemon* daemon_ = nullptr;  // guarded by daemon_mu_
  // what the daemon serves (kept alive while it does); guarded by daemon_mu_
  std::shared_ptr<const TlsCertificateReloader::Material> material_;

  std::mutex mu_;
  std::condition_variable wake_;
  absl::flat_hash_map<MHD_Connection*, OpenConnection> open_;  // guarded
  bool stopping_ = false;                                      // by mu_
  std::thread deadline_thread_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_METRICS_HTTP_SERVER_H_
