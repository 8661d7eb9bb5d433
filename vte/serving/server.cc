#include "vte/serving/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <thread>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "vte/serving/log.h"
#include "vte/serving/metrics_http_server.h"
#include "vte/serving/server_config.h"
#include "vte/serving/server_credentials.h"
#include "vte/serving/tls_certificate_reloader.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/util/spare_cores.h"

namespace vte::serving {
namespace {

// For the start-up line: "off", "tls", "tls_optional_client_cert" (client
// certificates verified when presented) or "mtls" (required).
absl::string_view TlsMode(const v1::TlsConfig& tls) {
  if (tls.cert_file().empty()) return "off";
  if (tls.require_client_cert()) return "mtls";
  return tls.client_ca_file().empty() ? "tls" : "tls_optional_client_cert";
}

}  // namespace

absl::StatusOr<std::unique_ptr<VteServer>> VteServer::Start(Options options) {
  auto server = std::make_unique<VteServer>(Key(), std::move(options));
  VteServer& s = *server;
  const v1::ServerConfig& config = s.options_.config;

  // a bad TLS file fails before the models load
  auto credentials = DataPlaneCredentials(config);
  if (!credentials.ok()) return credentials.status();
  s.data_plane_credentials_ = *std::move(credentials);

  s.metrics_ = std::make_unique<ServingMetrics>();
  if (config.metrics_address() != "none") {
    std::shared_ptr<TlsCertificateReloader> metrics_tls;
    if (config.has_metrics_tls()) {
      auto reloader = TlsCertificateReloader::Create(
          config.metrics_tls(), Clock::Real(), "metrics_tls");
      if (!reloader.ok()) return reloader.status();
      metrics_tls = *std::move(reloader);
    }
    auto http = MetricsHttpServer::Start(
        config.metrics_address(), s.metrics_->registry(),
        MetricsHttpServer::Limits(), std::move(metrics_tls));
    if (!http.ok()) return http.status();
    s.metrics_http_ = *std::move(http);
    s.metrics_port_ = s.metrics_http_->port();
  }

  ModelRepository::Options repo;
  repo.root = config.model_repository();
  repo.poll_interval = PollInterval(config);
  repo.loader = s.options_.loader;
  repo.metrics = s.metrics_.get();
  repo.retain_previous = RetainPrevious(config);
  auto repository = ModelRepository::Create(std::move(repo));
  if (!repository.ok()) return repository.status();
  s.repository_ = *std::move(repository);

  InferencePool::Options pool;
  pool.threads = config.worker_threads();
  pool.queue_capacity = config.limits().queue_size();
  pool.batching = config.batching().enabled();
  pool.max_batch_rows = config.batching().max_batch_size();
  pool.max_queue_delay = MaxQueueDelay(config);
  pool.metrics = s.metrics_.get();
  s.pool_ = std::make_unique<InferencePool>(pool);
  // the CPU the operator gave the workers: a lone call may borrow an idle
  // worker's core for an independent branch of its work
  SpareCores::Enable(config.worker_threads() *
                     std::max(1, config.torch_threads_per_worker()));

  VteServiceImpl::Options service;
  service.config = config;
  service.repository = s.repository_.get();
  service.pool = s.pool_.get();
  service.metrics = s.metrics_.get();
  s.service_ = std::make_unique<VteServiceImpl>(std::move(service));

  // grpc.health.v1 and reflection are process-wide switches read at build
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen_address(), s.data_plane_credentials_,
                           &s.grpc_port_);
  const bool admin_listener = config.admin_address() != "none";
  if (admin_listener) {
    builder.AddListeningPort(config.admin_address(),
                             AdminCredentials(config.admin_address()),
                             &s.admin_port_);
  }
  builder.RegisterService(s.service_.get());
  // the 4 MiB default refuses a few long trajectories per call
  builder.SetMaxReceiveMessageSize(
      static_cast<int>(config.limits().max_message_bytes()));
  builder.SetMaxSendMessageSize(
      static_cast<int>(config.limits().max_message_bytes()));
  s.server_ = builder.BuildAndStart();
  // ports are bound in order, so the first one still 0 is the one that failed
  const bool data_failed = s.grpc_port_ == 0;
  if (s.server_ == nullptr || data_failed ||
      (admin_listener && s.admin_port_ == 0)) {
    s.server_.reset();
    s.pool_->Shutdown();
    s.repository_->Stop();
    return absl::UnavailableError(
        data_failed ? absl::StrCat("listen_address: cannot listen on ",
                                   config.listen_address())
                    : absl::StrCat("admin_address: cannot listen on ",
                                   config.admin_address()));
  }
  // a Unix socket has no port (gRPC reports 1 for it)
  if (absl::StartsWith(config.admin_address(), "unix:")) s.admin_port_ = 0;
  grpc::HealthCheckServiceInterface* health =
      s.server_->GetHealthCheckService();
  health->SetServingStatus("", true);
  health->SetServingStatus(kVteServiceName, true);
  Log(LogLevel::kInfo, "server_started",
      {{"grpc", config.listen_address()},
       {"grpc_port", s.grpc_port_},
       {"tls", TlsMode(config.tls())},
       {"admin", config.admin_address()},
       {"admin_port", s.admin_port_},
       {"metrics_port", s.metrics_port_},
       {"metrics_tls", config.has_metrics_tls() ? "on" : "off"},
       {"models", config.model_repository()},
       {"workers", config.worker_threads()},
       {"batching", config.batching().enabled() ? "on" : "off"}});
  return server;
}

VteServer::VteServer(Key, Options options) : options_(std::move(options)) {}

VteServer::~VteServer() {
  Drain(absl::ZeroDuration());
  metrics_http_.reset();
}

void VteServer::Drain(absl::Duration grace, absl::Duration notice) {
  std::call_once(drained_, [&] {
    if (server_ == nullptr) return;
    absl::Time start = absl::Now();
    Log(LogLevel::kInfo, "server_draining",
        {{"grace_ms", absl::ToInt64Milliseconds(grace)},
         {"notice_ms", absl::ToInt64Milliseconds(notice)},
         {"queued", pool_->queue_depth()}});
    // probes see NOT_SERVING first; after the notice new calls are refused
    // and the calls in flight finish, then the server stops. (A plain
    // Shutdown(deadline) would also wait for idle clients to hang up.)
    server_->GetHealthCheckService()->Shutdown();
    absl::SleepFor(std::min(notice, grace));
    service_->StartDraining();
    const bool finished = service_->WaitIdle(start + grace);
    const int64_t cancelled = finished ? 0 : service_->in_flight();
    // a call that just finished may still be sending its status, which
    // cancelling it would replace: gRPC waits a moment for it (only a
    // moment, since it waits for idle clients' connections as well)
    constexpr absl::Duration kStatusFlush = absl::Milliseconds(200);
    const bool flush = finished && grace > absl::ZeroDuration();
    server_->Shutdown(absl::ToChronoTime(
        absl::Now() + (flush ? kStatusFlush : absl::ZeroDuration())));
    pool_->Shutdown();
    repository_->Stop();
    server_->Wait();
    Log(finished ? LogLevel::kInfo : LogLevel::kWarning, "server_stopped",
        {{"drain_ms", absl::ToInt64Milliseconds(absl::Now() - start)},
         {"cancelled_calls", cancelled}});
  });
}

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;
volatile std::sig_atomic_t g_reload_signal = 0;

extern "C" void OnStopSignal(int signal) { g_stop_signal = signal; }
extern "C" void OnReloadSignal(int) { g_reload_signal = 1; }

void InstallSignalHandlers() {
  struct sigaction stop = {};
  stop.sa_handler = OnStopSignal;
  sigemptyset(&stop.sa_mask);
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);
  struct sigaction reload = {};
  reload.sa_handler = OnReloadSignal;
  sigemptyset(&reload.sa_mask);
  sigaction(SIGHUP, &reload, nullptr);
}

// Drains; if calls still computing when the grace ends (a forward pass
// cannot be interrupted) keep the drain from finishing within
// kExitSlack after it, ends the process with exit code 0 instead of
// waiting for them (their clients were cancelled when the grace ended).
void DrainOrExit(VteServer& server, absl::Duration grace,
                 absl::Duration notice) {
  constexpr absl::Duration kExitSlack = absl::Milliseconds(500);
  const absl::Time start = absl::Now();
  absl::Notification drained;
  std::thread drain([&] {
    server.Drain(grace, notice);
    drained.Notify();
  });
  if (drained.WaitForNotificationWithDeadline(start + grace + kExitSlack)) {
    drain.join();
    return;
  }
  Log(LogLevel::kWarning, "server_exit_forced",
      {{"drain_ms", absl::ToInt64Milliseconds(absl::Now() - start)},
       {"reason", "calls still computing after the grace"}});
  std::cout.flush();
  std::fflush(nullptr);
  std::_Exit(0);
}

}  // namespace

int ServerMain(int argc, char** argv, const ServerMainHooks& hooks) {
  std::string config_path = "deploy/server.pbtxt";
  std::string listen_address, metrics_address, admin_address, model_repository,
      port_file;
  FlagSet flags;
  flags.String("config", &config_path,
               "server configuration (text vte.v1.ServerConfig)");
  flags.String("listen_address", &listen_address, "overrides listen_address");
  flags.String("metrics_address", &metrics_address,
               "overrides metrics_address (\"none\" disables)");
  flags.String("admin_address", &admin_address,
               "overrides admin_address (\"none\" disables)");
  flags.String("model_repository", &model_repository,
               "overrides model_repository");
  flags.String("port_file", &port_file,
               "once serving, write \"grpc_port=N\\nmetrics_port=M\\n"
               "admin_port=A\\n\" here");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags(
          "vte-server", "--config <server.pbtxt> [flags]", args, flags);
      rc >= 0) {
    return rc;
  }

  auto config = LoadServerConfig(config_path);
  if (!config.ok()) {
    std::cerr << "vte-server: " << config.status().message() << "\n";
    return 1;
  }
  if (!listen_address.empty()) config->set_listen_address(listen_address);
  if (!metrics_address.empty()) config->set_metrics_address(metrics_address);
  if (!admin_address.empty()) config->set_admin_address(admin_address);
  if (!model_repository.empty()) config->set_model_repository(model_repository);
  if (auto s = ValidateServerConfig(*config); !s.ok()) {
    std::cerr << "vte-server: " << s.message() << "\n";
    return 1;
  }
  if (hooks.set_compute_threads)
    hooks.set_compute_threads(config->torch_threads_per_worker());

  InstallSignalHandlers();
  auto server = VteServer::Start({*config, hooks.loader});
  if (!server.ok()) {
    Log(LogLevel::kError, "server_start_failed",
        {{"code", StatusCodeName(server.status().code())},
         {"error", server.status().message()}});
    return 1;
  }
  if (!port_file.empty()) {
    auto s = WriteFileAtomically(
        port_file,
        absl::StrCat("grpc_port=", (*server)->grpc_port(),
                     "\nmetrics_port=", (*server)->metrics_port(),
                     "\nadmin_port=", (*server)->admin_port(), "\n"));
    if (!s.ok()) {
      Log(LogLevel::kError, "port_file_failed", {{"error", s.message()}});
      (*server)->Drain(absl::ZeroDuration());
      return 1;
    }
  }

  // the handlers only set flags; act on them here
  while (g_stop_signal == 0) {
    if (g_reload_signal != 0) {
      g_reload_signal = 0;
      Log(LogLevel::kInfo, "reload_requested", {{"by", "SIGHUP"}});
      (*server)->repository().ReloadAsync([](auto) {});
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  Log(LogLevel::kInfo, "signal_received",
      {{"signal", g_stop_signal == SIGTERM ? "SIGTERM" : "SIGINT"}});
  DrainOrExit(**server, ShutdownGrace(*config), DrainNotice(*config));
  return 0;
}

}  // namespace vte::serving
