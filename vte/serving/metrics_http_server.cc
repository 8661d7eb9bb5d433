#include "vte/serving/metrics_http_server.h"

#include <microhttpd.h>
#include <netdb.h>
#include <netinet/in.h>
#include <prometheus/text_serializer.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/serving/log.h"

namespace vte::serving {

struct MetricsHttpCallbacks {
  static MHD_Result Reply(MHD_Connection* connection, unsigned int code,
                          const char* type, const std::string& body) {
    MHD_Response* response = MHD_create_response_from_buffer(
        body.size(), const_cast<char*>(body.data()), MHD_RESPMEM_MUST_COPY);
    if (response == nullptr) return MHD_NO;
    MHD_add_response_header(response, MHD_HTTP_HEADER_CONTENT_TYPE, type);
    MHD_add_response_header(response, MHD_HTTP_HEADER_CONNECTION, "close");
    const MHD_Result queued = MHD_queue_response(connection, code, response);
    MHD_destroy_response(response);
    return queued;
  }

  // Called once the request head is complete; the answer needs no body.
  static MHD_Result Answer(void* self, MHD_Connection* connection,
                           const char* url, const char* method,
                           const char* /*version*/, const char* /*upload_data*/,
                           size_t* /*upload_data_size*/, void** /*request*/) {
    const auto* server = static_cast<const MetricsHttpServer*>(self);
    if (std::strcmp(method, MHD_HTTP_METHOD_GET) != 0) {
      return Reply(connection, MHD_HTTP_METHOD_NOT_ALLOWED, "text/plain",
                   "GET only\n");
    }
    if (std::strcmp(url, "/metrics") != 0) {
      return Reply(connection, MHD_HTTP_NOT_FOUND, "text/plain",
                   "see /metrics\n");
    }
    return Reply(
        connection, MHD_HTTP_OK, "text/plain; version=0.0.4; charset=utf-8",
        prometheus::TextSerializer().Serialize(server->registry_->Collect()));
  }

  static void Notify(void* self, MHD_Connection* connection,
                     void** /*socket_context*/,
                     MHD_ConnectionNotificationCode code) {
    auto* server = static_cast<MetricsHttpServer*>(self);
    if (code == MHD_CONNECTION_NOTIFY_STARTED) {
      const MHD_ConnectionInfo* info = MHD_get_connection_info(
          connection, MHD_CONNECTION_INFO_CONNECTION_FD);
      server->Track(connection, info == nullptr ? -1 : info->connect_fd, true);
    } else {
      server->Track(connection, -1, false);
    }
  }
};

namespace {

// A bound, listening, non-blocking socket for "host:port".
absl::StatusOr<int> Listen(const std::string& address) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat("metrics_address: '", address, "' is not host:port"));
  }
  std::string host = address.substr(0, colon);
  const std::string port = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  addrinfo hints = {};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (int rc = getaddrinfo(host.empty() ? nullptr : host.c_str(), port.c_str(),
                           &hints, &found);
      rc != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "metrics_address: cannot resolve '", address, "': ", gai_strerror(rc)));
  }
  int fd = -1;
  std::string error = "no address";
  for (addrinfo* a = found; a != nullptr && fd < 0; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK,
                a->ai_protocol);
    if (fd < 0) continue;
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (bind(fd, a->ai_addr, a->ai_addrlen) != 0 || listen(fd, 64) != 0) {
      error = strerror(errno);
      close(fd);
      fd = -1;
    }
  }
  freeaddrinfo(found);
  if (fd < 0) {
    return absl::UnavailableError(absl::StrCat(
        "metrics_address: cannot listen on ", address, ": ", error));
  }
  return fd;
}

int BoundPort(int fd) {
  sockaddr_storage bound = {};
  socklen_t len = sizeof(bound);
  getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
  return bound.ss_family == AF_INET6
             ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
             : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
}

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& address, std::shared_ptr<prometheus::Registry> registry,
    Limits limits, std::shared_ptr<TlsCertificateReloader> tls) {
  if (tls != nullptr && !MHD_is_feature_supported(MHD_FEATURE_TLS)) {
    return absl::UnavailableError(
        "metrics_tls: this libmicrohttpd was built without TLS");
  }
  auto fd = Listen(address);
  if (!fd.ok()) return fd.status();
  auto server = std::make_unique<MetricsHttpServer>(
      Key(), BoundPort(*fd), std::move(registry), limits, std::move(tls));
  {
    std::lock_guard<std::mutex> lock(server->daemon_mu_);
    if (server->tls_ != nullptr) server->material_ = server->tls_->current();
    server->daemon_ = server->StartDaemon(*fd, server->material_);
  }
  if (server->daemon_ == nullptr) {
    close(*fd);
    return absl::UnavailableError(
        absl::StrCat("metrics_address: cannot serve HTTP on ", address,
                     " (libmicrohttpd did not start)"));
  }
  server->deadline_thread_ =
      std::thread([s = server.get()] { s->EnforceDeadlines(); });
  return server;
}

MHD_Daemon* MetricsHttpServer::StartDaemon(
    int fd, std::shared_ptr<const TlsCertificateReloader::Material> material) {
  const auto idle_seconds = static_cast<unsigned int>(
      std::max(1.0, std::ceil(absl::ToDoubleSeconds(limits_.idle_timeout))));
  std::vector<MHD_OptionItem> options = {
      {MHD_OPTION_LISTEN_SOCKET, fd, nullptr},
      {MHD_OPTION_THREAD_POOL_SIZE, std::max(1, limits_.threads), nullptr},
      {MHD_OPTION_CONNECTION_LIMIT, std::max(1, limits_.max_connections),
       nullptr},
      {MHD_OPTION_CONNECTION_TIMEOUT, static_cast<intptr_t>(idle_seconds),
       nullptr},
      {MHD_OPTION_NOTIFY_CONNECTION,
       reinterpret_cast<intptr_t>(&MetricsHttpCallbacks::Notify), this}};
  unsigned int flags = MHD_USE_AUTO_INTERNAL_THREAD | MHD_USE_ITC;
  if (material != nullptr) {
    flags |= MHD_USE_TLS;
    options.push_back(
        {MHD_OPTION_HTTPS_MEM_KEY, 0,
         const_cast<char*>(material->identity.private_key.c_str())});
    options.push_back(
        {MHD_OPTION_HTTPS_MEM_CERT, 0,
         const_cast<char*>(material->identity.cert_chain.c_str())});
  }
  options.push_back({MHD_OPTION_END, 0, nullptr});
  // (MHD owns the listening socket from here on and closes it when stopped)
  return MHD_start_daemon(flags, 0, nullptr, nullptr,
                          &MetricsHttpCallbacks::Answer, this, MHD_OPTION_ARRAY,
                          options.data(), MHD_OPTION_END);
}

void MetricsHttpServer::RotateIfChanged() {
  auto material = tls_->Refresh();
  std::unique_lock<std::mutex> lock(daemon_mu_);
  if (material->generation == material_->generation) return;
  // the socket outlives the old daemon: the new one serves from it at once
  const MHD_socket fd = MHD_quiesce_daemon(daemon_);
  if (fd == MHD_INVALID_SOCKET) return;
  MHD_Daemon* fresh = StartDaemon(fd, material);
  if (fresh == nullptr) {
    Log(LogLevel::kError, "metrics_tls_rotation_failed",
        {{"generation", material->generation}});
    close(fd);
    return;
  }
  MHD_Daemon* old = daemon_;
  daemon_ = fresh;
  material_ = material;
  lock.unlock();
  // (closing the old daemon's connections reports them through Track)
  MHD_stop_daemon(old);
  Log(LogLevel::kInfo, "metrics_tls_rotated",
      {{"subject", material->identity.subject},
       {"generation", material->generation}});
}

int64_t MetricsHttpServer::tls_generation() const {
  std::lock_guard<std::mutex> lock(daemon_mu_);
  return material_ == nullptr ? 0 : material_->generation;
}

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& address,
    std::shared_ptr<prometheus::Registry> registry) {
  return Start(address, std::move(registry), Limits());
}

MetricsHttpServer::MetricsHttpServer(
    Key, int port, std::shared_ptr<prometheus::Registry> registry,
    Limits limits, std::shared_ptr<TlsCertificateReloader> tls)
    : port_(port),
      registry_(std::move(registry)),
      limits_(limits),
      tls_(std::move(tls)) {}

MetricsHttpServer::~MetricsHttpServer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (deadline_thread_.joinable()) deadline_thread_.join();
  // (stopping the daemon reports every connection closed through Track)
  std::lock_guard<std::mutex> lock(daemon_mu_);
  if (daemon_ != nullptr) MHD_stop_daemon(daemon_);
}

void MetricsHttpServer::Track(MHD_Connection* connection, int fd, bool opened) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!opened) {
      open_.erase(connection);
      return;
    }
    if (fd < 0) return;
    open_[connection] = {fd, absl::Now() + limits_.request_deadline};
  }
  wake_.notify_all();
}

void MetricsHttpServer::EnforceDeadlines() {
  std::unique_lock<std::mutex> lock(mu_);
  absl::Time next_refresh = tls_ == nullptr ? absl::InfiniteFuture()
                                            : absl::Now() + limits_.tls_refresh;
  while (!stopping_) {
    absl::Time now = absl::Now();
    if (now >= next_refresh) {
      // (without mu_: stopping a replaced daemon reports through Track)
      lock.unlock();
      RotateIfChanged();
      lock.lock();
      now = absl::Now();
      next_refresh = now + limits_.tls_refresh;
      if (stopping_) break;
    }
    absl::Time next = next_refresh;
    for (auto& [connection, open] : open_) {
      if (open.deadline <= now) {
        // the connection's thread sees the socket end and closes it; the
        // socket stays ours to touch until Track forgets it
        shutdown(open.fd, SHUT_RDWR);
        open.deadline = absl::InfiniteFuture();
      } else {
        next = std::min(next, open.deadline);
      }
    }
    if (next == absl::InfiniteFuture()) {
      wake_.wait(lock);
    } else {
      wake_.wait_for(lock, absl::ToChronoNanoseconds(next - now));
    }
  }
}

}  // namespace vte::serving
