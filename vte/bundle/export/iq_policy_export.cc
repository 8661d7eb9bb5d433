#include "vte/bundle/export/iq_policy_export.h"

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/message_differencer.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/bundle/policy_conditioning.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/serving/servable.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using google::protobuf::util::MessageDifferencer;
using vte::v1::IqLearnRunInfo;
using vte::v1::ModelManifest;

absl::Status CheckRunFitsBundle(const IqLearnRunInfo& run,
                                const ModelManifest& m,
                                const std::string& run_dir) {
  auto refuse = [&](const std::string& why) {
    return absl::FailedPreconditionError(
        absl::StrCat(run_dir, " does not fit bundle ", m.name(), " version ",
                     m.version(), ": ", why));
  };
  if (run.env_id() != m.env_id() || run.obs_dim() != m.obs_dim() ||
      run.act_dim() != m.act_dim()) {
    return refuse(absl::StrCat("the run is for ", run.env_id(), " (",
                               run.obs_dim(), "/", run.act_dim(),
                               "), the bundle for ", m.env_id(), " (",
                               m.obs_dim(), "/", m.act_dim(), ")"));
  }
  const bool standardized = m.preprocessing().standardize_observations();
  if (run.standardize_observations() != standardized ||
      (standardized && !MessageDifferencer::Equals(run.observation_stats(),
                                                   m.observation_stats()))) {
    return refuse("the observation statistics differ");
  }
  if (run.conditioning() == ModelManifest::EMBEDDING) {
    const char* role =
        m.encoder() == ModelManifest::SKILL_POOLING ? "love" : "vte";
    auto it = m.files().find(role);
    if (it == m.files().end() ||
        it->second.fnv1a64() != run.encoder_fnv1a64()) {
      return refuse(
          absl::StrCat("the run was conditioned on embeddings of "
                       "another encoder (files[",
                       role, "] digest differs)"));
    }
    if (run.cond_dim() != m.embedding_dim() ||
        !MessageDifferencer::Equals(run.embedding_stats(),
                                    m.embedding_stats())) {
      return refuse("the embedding width or statistics differ");
    }
  } else if (run.conditioning() == ModelManifest::ONE_HOT_LEVEL) {
    if (run.cond_dim() != m.level_names_size() ||
        !std::equal(run.level_names().begin(), run.level_names().end(),
                    m.level_names().begin(), m.level_names().end())) {
      return refuse("the level names differ");
    }
  } else {
    return refuse(absl::StrCat("unknown conditioning ",
                               static_cast<int>(run.conditioning())));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<int64_t> ExportIqPolicy(const IqPolicyExportOptions& o) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle,
                       LoadBundle(o.bundle_dir));
  const ModelManifest& old = bundle->manifest();
  VTE_ASSIGN_OR_RETURN(const IqLearnRunInfo run, ReadIqLearnRunInfo(o.run_dir));
  VTE_RETURN_IF_ERROR(CheckRunFitsBundle(run, old, o.run_dir));
  VTE_ASSIGN_OR_RETURN(
      const vte::v1::IqLearnConfig config,
      ReadTextProto<vte::v1::IqLearnConfig>(o.run_dir + "/config.pbtxt"));
  const std::string actor =
      o.actor_path.empty() ? o.run_dir + "/policy.pt" : o.actor_path;
  if (!FileExists(actor)) {
    return absl::NotFoundError(absl::StrCat(
        actor, " does not exist (has the run reached total_steps?)"));
  }
  // the actor must be the architecture the manifest will announce
  VTE_RETURN_IF_ERROR(LoadActor(actor, run.obs_dim() + run.cond_dim(),
                                run.act_dim(), run.hidden_layers(),
                                run.hidden_width())
                          .status());

  BundleParts parts;
  parts.manifest = old;
  ModelManifest& m = parts.manifest;
  m.set_act_policy(ModelManifest::CONDITIONAL_IQ);
  m.set_act_conditioned_on(run.conditioning());
  m.set_act_hidden(run.hidden_width());
  m.set_act_layers(run.hidden_layers());
  for (const auto& [role, ref] : old.files()) {
    if (role != "policy")
      parts.weight_files[role] = o.bundle_dir + "/" + ref.path();
  }
  parts.weight_files["policy"] = actor;
  parts.command_line = o.command_line;
  parts.seeds["iq_learn"] = config.off_policy().seed();
  if (auto log = CsvWriter::Read(o.run_dir + "/eval.csv");
      log.ok() && !log->rows.empty() && log->Column("wall_seconds") >= 0) {
    parts.stage_seconds["iq_learn"] =
        log->rows.back()[log->Column("wall_seconds")];
  }
  parts.metrics = o.metrics;
  return ExportBundle(parts, o.models_root,
                      o.name.empty() ? old.name() : o.name, 0);
}

}  // namespace vte
