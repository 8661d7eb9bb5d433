#include "vte/serving/server_config.h"

#include <cmath>
#include <tuple>

#include "absl/strings/str_cat.h"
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

}  // namespace

v1::ServerConfig WithDefaults(v1::ServerConfig c) {
  if (c.listen_address().empty()) c.set_listen_address("0.0.0.0:8500");
  if (c.metrics_address().empty()) c.set_metrics_address("0.0.0.0:8501");
  if (c.model_repository().empty()) c.set_model_repository("models");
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
  return c;
}

absl::Status ValidateServerConfig(const v1::ServerConfig& c) {
  if (auto s = HostPort("listen_address", c.listen_address()); !s.ok())
    return s;
  if (c.metrics_address() != "none") {
    if (auto s = HostPort("metrics_address", c.metrics_address()); !s.ok())
      return s;
  }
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
