// vte-client models, health, reload. reload calls the admin RPC
// ReloadModels, so its --server defaults to the admin listener
// (127.0.0.1:8502, plaintext, local callers only); on the data plane the
// server answers it only over mutual TLS for a client certificate listed in
// its admin_identities (pass --server and the --tls_* flags).
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/commands.h"
#include "client/common.h"

namespace vte::client_cli {

int Models(const Args& args) {
  ServerFlags server;
  std::string model;
  FlagSet flags;
  server.Register(flags);
  flags.String("model", &model, "only this model (default: all)");
  if (int rc = ParseCommandFlags("vte-client models", "[flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("models", connected.status());
  client::VteClient& client = *connected;
  auto list = client.ListModels();
  if (!list.ok()) return Fail("models", list.status());
  for (const v1::ModelSummary& m : list->models()) {
    if (!model.empty() && m.name() != model) continue;
    absl::PrintF("%s (%s): latest version %d\n", m.name(),
                 m.env_id().empty() ? "-" : m.env_id(), m.latest_version());
    for (const v1::ModelVersionStatus& v : m.versions()) {
      absl::PrintF("  version %d: %s%s\n", v.version(),
                   v1::ModelVersionStatus::State_Name(v.state()),
                   v.error().empty() ? "" : " (" + v.error() + ")");
    }
    if (m.latest_version() == 0) continue;
    auto meta = client.GetModelMetadata(m.name());
    if (!meta.ok()) return Fail("models", meta.status());
    const v1::ModelManifest& man = meta->manifest();
    absl::PrintF("  obs_dim %d  act_dim %d  embedding_dim %d  levels [%s]\n",
                 meta->obs_dim(), meta->act_dim(), meta->embedding_dim(),
                 absl::StrJoin(meta->level_names(), ", "));
    absl::PrintF("  encoder %s  act policy %s\n",
                 v1::ModelManifest::Encoder_Name(man.encoder()),
                 v1::ModelManifest::ActPolicy_Name(man.act_policy()));
    for (const auto& [metric, value] : man.metrics()) {
      absl::PrintF("  metric %s = %g\n", metric, value);
    }
    const v1::ProvenanceInfo& p = man.provenance();
    if (!p.dataset_path().empty()) {
      absl::PrintF("  dataset %s (fnv1a64 %016x)\n", p.dataset_path(),
                   p.dataset_fnv1a64());
    }
    if (!p.git_commit().empty())
      absl::PrintF("  git commit %s\n", p.git_commit());
    if (!p.created().empty()) absl::PrintF("  created %s\n", p.created());
    const v1::ServingLimits& l = meta->limits();
    absl::PrintF(
        "  limits: %d steps per trajectory, %d trajectories / %d states / %d "
        "steps per "
        "call, %d bytes per message\n",
        l.max_steps_per_trajectory(), l.max_trajectories_per_call(),
        l.max_states_per_call(), l.max_total_steps_per_call(),
        l.max_message_bytes());
  }
  return 0;
}

int Health(const Args& args) {
  ServerFlags server;
  server.timeout_seconds = 5.0;
  std::string service;
  FlagSet flags;
  server.Register(flags);
  flags.String("service", &service,
               "service to check (\"\" = the server; e.g. vte.v1.VteService)");
  if (int rc = ParseCommandFlags("vte-client health", "[flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("health", connected.status());
  client::VteClient& client = *connected;
  auto status = client.Health(service);
  if (!status.ok()) return Fail("health", status.status());
  std::cout << grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
                   *status)
            << "\n";
  return *status == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
}

int Reload(const Args& args) {
  ServerFlags server;
  server.server = kDefaultAdminServer;
  server.timeout_seconds = 300.0;
  FlagSet flags;
  server.Register(flags);
  if (int rc = ParseCommandFlags("vte-client reload", "[flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto connected = server.Connect();
  if (!connected.ok()) return Fail("reload", connected.status());
  client::VteClient& client = *connected;
  auto changes = client.ReloadModels();
  if (!changes.ok()) return Fail("reload", changes.status());
  if (changes->changes().empty()) std::cout << "no changes\n";
  bool failed = false;
  for (const auto& c : changes->changes()) {
    absl::PrintF("%s version %d: %s%s\n", c.model(), c.version(),
                 v1::ReloadModelsResponse::Change::Kind_Name(c.kind()),
                 c.error().empty() ? "" : " (" + c.error() + ")");
    failed |= c.kind() == v1::ReloadModelsResponse::Change::FAILED;
  }
  return failed ? 1 : 0;
}

}  // namespace vte::client_cli
