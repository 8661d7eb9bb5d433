#include "vte/serving/server_config.h"

#include <cmath>
#include <tuple>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/proto_text.h"

namespace vte::serving {
namespace {

absl::Status AtLeast(absl::string_view field, int64_t value, int64_t min) {
  if (value >= min) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": ", value, ", must be >= ", min));
}

absl::Status HostPort(absl::string_view field, const std::string& address) {
  size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon + 1 == address.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": '", address, "' is not host:port"));
  }
  return absl::OkStatus();
}

// The admin listener takes local peers only, so its host must be one.
absl::Status AdminAddress(const v1::ServerConfig& c) {
  const std::string& a = c.admin_address();
  if (a == "none") return absl::OkStatus();
  if (absl::StartsWith(a, "unix:")) {
    if (a.size() > 5) return absl::OkStatus();
    return absl::InvalidArgumentError("admin_address: 'unix:' names no path");
  }
  if (auto s = HostPort("admin_address", a); !s.ok()) return s;
  const absl::string_view host = absl::string_view(a).substr(0, a.rfind(':'));
  if (host != "localhost" && host != "[::1]" &&
      !absl::StartsWith(host, "127.")) {
    return absl::InvalidArgumentError(absl::StrCat(
        "admin_address: '", a,
        "' is not a loopback address (127.0.0.1:PORT, [::1]:PORT, "
        "localhost:PORT), unix:PATH or none; remote admin calls go through "
        "admin_identities over mutual TLS"));
  }
  // (port 0 picks a free port per listener, so only fixed ports collide)
  if (!absl::EndsWith(a, ":0") &&
      (a == c.listen_address() || a == c.metrics_address())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "admin_address: '", a, "' is also listen_address or metrics_address"));
  }
  return absl::OkStatus();
}

// metrics_tls: a certificate and its key, nothing else.
absl::Status MetricsTlsFields(const v1::ServerConfig& c) {
  if (!c.has_metrics_tls()) return absl::OkStatus();
  const v1::TlsConfig& t = c.metrics_tls();
  if (t.cert_file().empty() || t.key_file().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        t.cert_file().empty() ? "metrics_tls.cert_file"
                              : "metrics_tls.key_file",
        ": unset; HTTPS for /metrics needs cert_file and key_file"));
  }
  if (!t.client_ca_file().empty() || t.require_client_cert()) {
    return absl::InvalidArgumentError(
        "metrics_tls.client_ca_file: not supported (scrapers are not asked "
        "for certificates; restrict them with a NetworkPolicy)");
  }
  if (c.metrics_address() == "none") {
    return absl::InvalidArgumentError(
        "metrics_tls: set, but metrics_address is \"none\"");
  }
  return absl::OkStatus();
}

// Which TLS fields go together (the files themselves are checked when the
// server starts, tls_files.h).
absl::Status TlsFields(const v1::ServerConfig& c) {
  const v1::TlsConfig& t = c.tls();
  if (t.cert_file().empty() != t.key_file().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(t.cert_file().empty() ? "tls.cert_file" : "tls.key_file",
                     ": unset, but ",
                     t.cert_file().empty() ? "tls.key_file" : "tls.cert_file",
                     " is set; TLS needs both"));
  }
  if (t.cert_file().empty() && !t.client_ca_file().empty()) {
    return absl::InvalidArgumentError(
        "tls.client_ca_file: set without tls.cert_file and tls.key_file");
  }
  if (t.require_client_cert() && t.client_ca_file().empty()) {
    return absl::InvalidArgumentError(
        "tls.require_client_cert: needs tls.client_ca_file (the CA client "
        "certificates are verified against)");
  }
  if (c.admin_identities_size() > 0 && t.client_ca_file().empty()) {
    return absl::InvalidArgumentError(
        "admin_identities: need tls.client_ca_file (identities are read from "
        "verified client certificates)");
  }
  for (int i = 0; i < c.admin_identities_size(); ++i) {
    if (c.admin_identities(i).empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("admin_identities[", i, "]: empty"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

v1::ServerConfig WithDefaults(v1::ServerConfig c) {
  if (c.listen_address().empty()) c.set_listen_address("0.0.0.0:8500");
  if (c.metrics_address().empty()) c.set_metrics_address("0.0.0.0:8501");
  if (c.model_repository().empty()) c.set_model_repository(kModelRepositoryDir);
  if (!c.has_poll_interval_seconds()) c.set_poll_interval_seconds(1.0);
  if (c.worker_threads() == 0) c.set_worker_threads(2);
  if (c.torch_threads_per_worker() == 0) c.set_torch_threads_per_worker(1);
  v1::BatchingConfig* b = c.mutable_batching();
  if (b->max_batch_size() == 0) b->set_max_batch_size(64);
  v1::ServerLimits* l = c.mutable_limits();
  if (l->max_message_bytes() == 0) l->set_max_message_bytes(64 << 20);
  if (l->max_steps_per_trajectory() == 0) l->set_max_steps_per_trajectory(1000);
  if (l->max_trajectories_per_call() == 0)
    l->set_max_trajectories_per_call(256);
  if (l->max_states_per_call() == 0) l->set_max_states_per_call(4096);
  if (l->max_total_steps_per_call() == 0)
    l->set_max_total_steps_per_call(65536);
  if (l->queue_size() == 0) l->set_queue_size(256);
  if (l->max_search_k() == 0) l->set_max_search_k(100);
  v1::StreamingConfig* st = c.mutable_streaming();
  if (st->max_streams() == 0) st->set_max_streams(64);
  if (st->idle_timeout_seconds() == 0) st->set_idle_timeout_seconds(60.0);
  if (st->first_message_timeout_seconds() == 0)
    st->set_first_message_timeout_seconds(5.0);
  if (st->max_streams_per_peer() == 0) st->set_max_streams_per_peer(16);
  if (!c.has_shutdown_grace_seconds()) c.set_shutdown_grace_seconds(10.0);
  if (c.error_logs_per_second() == 0) c.set_error_logs_per_second(10);
  if (!c.has_retain_previous_seconds()) c.set_retain_previous_seconds(60.0);
  if (c.admin_address().empty()) c.set_admin_address("127.0.0.1:8502");
  return c;
}

absl::Status ValidateServerConfig(const v1::ServerConfig& c) {
  if (auto s = HostPort("listen_address", c.listen_address()); !s.ok())
    return s;
  if (c.metrics_address() != "none") {
    if (auto s = HostPort("metrics_address", c.metrics_address()); !s.ok())
      return s;
  }
  if (auto s = AdminAddress(c); !s.ok()) return s;
  if (auto s = TlsFields(c); !s.ok()) return s;
  if (auto s = MetricsTlsFields(c); !s.ok()) return s;
  if (!(c.poll_interval_seconds() >= 0.0) ||
      !std::isfinite(c.poll_interval_seconds())) {
    return absl::InvalidArgumentError(
        absl::StrCat("poll_interval_seconds: ", c.poll_interval_seconds(),
                     ", must be >= 0"));
  }
  if (!(c.shutdown_grace_seconds() >= 0.0) ||
      !std::isfinite(c.shutdown_grace_seconds())) {
    return absl::InvalidArgumentError(
        absl::StrCat("shutdown_grace_seconds: ", c.shutdown_grace_seconds(),
                     ", must be >= 0"));
  }
  if (!(c.drain_notice_seconds() >= 0.0) ||
      !std::isfinite(c.drain_notice_seconds())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "drain_notice_seconds: ", c.drain_notice_seconds(), ", must be >= 0"));
  }
  if (!(c.retain_previous_seconds() >= 0.0) ||
      !std::isfinite(c.retain_previous_seconds())) {
    return absl::InvalidArgumentError(
        absl::StrCat("retain_previous_seconds: ", c.retain_previous_seconds(),
                     ", must be >= 0"));
  }
  const v1::ServerLimits& l = c.limits();
  for (const auto& [field, value, min] : {
           std::make_tuple("worker_threads", int64_t{c.worker_threads()},
                           int64_t{1}),
           std::make_tuple("torch_threads_per_worker",
                           int64_t{c.torch_threads_per_worker()}, int64_t{1}),
           std::make_tuple("batching.max_batch_size",
                           int64_t{c.batching().max_batch_size()}, int64_t{1}),
           std::make_tuple("batching.max_queue_delay_micros",
                           c.batching().max_queue_delay_micros(), int64_t{0}),
           std::make_tuple("limits.max_message_bytes", l.max_message_bytes(),
                           int64_t{1024}),
           std::make_tuple("limits.max_steps_per_trajectory",
                           l.max_steps_per_trajectory(), int64_t{1}),
           std::make_tuple("limits.max_trajectories_per_call",
                           int64_t{l.max_trajectories_per_call()}, int64_t{1}),
           std::make_tuple("limits.max_states_per_call",
                           int64_t{l.max_states_per_call()}, int64_t{1}),
           std::make_tuple("limits.max_total_steps_per_call",
                           l.max_total_steps_per_call(), int64_t{1}),
           std::make_tuple("limits.queue_size", int64_t{l.queue_size()},
                           int64_t{1}),
           std::make_tuple("limits.max_search_k", int64_t{l.max_search_k()},
                           int64_t{1}),
           std::make_tuple("streaming.max_streams",
                           int64_t{c.streaming().max_streams()}, int64_t{1}),
           std::make_tuple("streaming.max_streams_per_peer",
                           int64_t{c.streaming().max_streams_per_peer()},
                           int64_t{1}),
           std::make_tuple("error_logs_per_second",
                           int64_t{c.error_logs_per_second()}, int64_t{1}),
       }) {
    if (auto s = AtLeast(field, value, min); !s.ok()) return s;
  }
  if (!(c.streaming().idle_timeout_seconds() > 0.0) ||
      !std::isfinite(c.streaming().idle_timeout_seconds())) {
    return absl::InvalidArgumentError(
        absl::StrCat("streaming.idle_timeout_seconds: ",
                     c.streaming().idle_timeout_seconds(), ", must be > 0"));
  }
  if (!(c.streaming().first_message_timeout_seconds() > 0.0) ||
      !std::isfinite(c.streaming().first_message_timeout_seconds())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "streaming.first_message_timeout_seconds: ",
        c.streaming().first_message_timeout_seconds(), ", must be > 0"));
  }
  if (l.max_message_bytes() > int64_t{2047} << 20) {
    return absl::InvalidArgumentError(
        absl::StrCat("limits.max_message_bytes: ", l.max_message_bytes(),
                     ", must be < 2 GiB"));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::ServerConfig> LoadServerConfig(const std::string& path) {
  auto parsed = ReadTextProto<v1::ServerConfig>(path);
  if (!parsed.ok()) return parsed.status();
  v1::ServerConfig config = WithDefaults(*std::move(parsed));
  if (auto s = ValidateServerConfig(config); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", s.message()));
  }
  return config;
}

absl::Duration PollInterval(const v1::ServerConfig& c) {
  return absl::Seconds(c.poll_interval_seconds());
}
absl::Duration ShutdownGrace(const v1::ServerConfig& c) {
  return absl::Seconds(c.shutdown_grace_seconds());
}
absl::Duration DrainNotice(const v1::ServerConfig& c) {
  return absl::Seconds(c.drain_notice_seconds());
}
absl::Duration StreamIdleTimeout(const v1::ServerConfig& c) {
  return absl::Seconds(c.streaming().idle_timeout_seconds());
}
absl::Duration StreamFirstMessageTimeout(const v1::ServerConfig& c) {
  return absl::Seconds(c.streaming().first_message_timeout_seconds());
}
absl::Duration RetainPrevious(const v1::ServerConfig& c) {
  return absl::Seconds(c.retain_previous_seconds());
}
absl::Duration MaxQueueDelay(const v1::ServerConfig& c) {
  return absl::Microseconds(c.batching().max_queue_delay_micros());
}

}  // namespace vte::serving
