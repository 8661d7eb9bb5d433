#include "vte/bundle/export/bc_policy_export.h"

#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/bundle/policy_conditioning.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/models/task_action_box.h"
#include "vte/models/training_statistics.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/sac.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/rollout/validation_score.h"
#include "vte/serving/servable.h"
#include "vte/train/obs_standardizer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"

namespace vte {

using vte::v1::ModelManifest;

namespace {

absl::StatusOr<std::unique_ptr<Bundle>> LoadBundleFor(
    const std::string& bundle_dir, const TrajectoryDataset& ds) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle, LoadBundle(bundle_dir));
  const ModelManifest& m = bundle->manifest();
  if (m.env_id() != ds.attrs.env_id || m.obs_dim() != ds.attrs.obs_dim ||
      m.act_dim() != ds.attrs.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(bundle_dir, " is a model of ", m.env_id(),
                     ", the dataset is of ", ds.attrs.env_id));
  }
  return bundle;
}

const vte::v1::Standardization* ObservationStats(const ModelManifest& m) {
  return m.preprocessing().standardize_observations() ? &m.observation_stats()
                                                      : nullptr;
}

// Holds the last `per_level` training episodes of each level out of
// `train` as validation demonstrations conditioned on their rows of
// `cond`, and sets po's score to the mean imitation error of one
// deterministic episode per demonstration. Returns the cloning episodes.
absl::StatusOr<std::vector<int>> UseValidation(
    const TrajectoryDataset& ds, const std::vector<int>& train,
    const torch::Tensor& cond, const vte::v1::Standardization* obs_stats,
    int per_level, BcPolicyOptions* po) {
  const int levels = static_cast<int>(ds.attrs.level_names.size());
  std::vector<bool> is_validation(ds.num_episodes(), false);
  std::vector<Demonstration> demos;
  for (int e : ValidationEpisodes(ds, train, per_level)) {
    is_validation[e] = true;
    const float* row = cond.data_ptr<float>() + e * cond.size(1);
    demos.push_back({e, ds.episodes[e].level, ds.episodes[e].ret,
                     std::vector<float>(row, row + cond.size(1))});
  }
  std::vector<int> rest;
  for (int e : train)
    if (!is_validation[e]) rest.push_back(e);
  if (rest.empty() || demos.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "validation_demos_per_level ", per_level, " leaves ", rest.size(),
        " training and ", demos.size(), " validation episodes"));
  }
  VTE_ASSIGN_OR_RETURN(ObsStandardizer standardize,
                       ObsStandardizer::Create(obs_stats, ds.attrs.obs_dim));
  const std::string env_id = ds.attrs.env_id;
  po->score = [demos, standardize = std::move(standardize), env_id,
               levels](SquashedGaussianActor& policy) {
    return ValidationImitationError(env_id, demos, levels, standardize, policy);
  };
  return rest;
}

// Trains the policy on the training episodes, with model selection when
// the options ask for it; records what was selected into `metrics`.
absl::StatusOr<SquashedGaussianActor> TrainSelectedBcPolicy(
    const BcPolicyExportOptions& o, const TrajectoryDataset& ds,
    const torch::Tensor& cond, const vte::v1::Standardization* obs_stats,
    std::map<std::string, double>* metrics) {
  BcPolicyOptions po = o.policy;
  po.out_dir = o.work_dir;
  const ActionBox box = TaskActionBox(ds.attrs.env_id, ds.attrs.act_dim);
  po.action_low = box.low;
  po.action_high = box.high;
  std::vector<int> train = TrainingEpisodes(ds);
  if (o.validation_demos_per_level > 0) {
    if (po.select_every <= 0) po.select_every = po.steps;
    VTE_ASSIGN_OR_RETURN(train,
                         UseValidation(ds, train, cond, obs_stats,
                                       o.validation_demos_per_level, &po));
  } else {
    po.select_every = 0;
  }
  BcSelection selection;
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor policy,
      TrainBcPolicy(ds, train, cond, obs_stats, po, &selection));
  if (selection.step >= 0 && metrics != nullptr) {
    (*metrics)["bc_selected_step"] = static_cast<double>(selection.step);
    (*metrics)["bc_validation_imitation_error"] = selection.score;
  }
  return policy;
}

torch::Tensor AsTensor(const ConditioningTable& table) {
  return torch::tensor(table.values).reshape({table.rows(), table.dim});
}

}  // namespace

absl::StatusOr<int64_t> ExportBcPolicy(const BcPolicyExportOptions& o,
                                       const TrajectoryDataset& ds) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle,
                       LoadBundleFor(o.bundle_dir, ds));
  const ModelManifest& old = bundle->manifest();
  const int dim = old.embedding_dim();
  VTE_ASSIGN_OR_RETURN(DatasetEmbeddings raw,
                       EmbedDataset(*bundle, ds, /*batch_size=*/16));
  // the conditioning exactly as Act will compute it: raw embedding z-scored
  // with the manifest's statistics; a bundle without them (skill pooling)
  // gets those of its training episodes, stored in the new version
  vte::v1::Standardization stats = old.embedding_stats();
  if (stats.mean_size() != dim) {
    const torch::Tensor all =
        torch::tensor(raw.mu).reshape({ds.num_episodes(), dim});
    stats =
        ToStandardization(TrainingColumnStatistics(all, TrainingEpisodes(ds)));
  }
  ConditioningTable table;
  table.kind = v1::ModelManifest::EMBEDDING;
  table.dim = dim;
  table.values = ZScoreEmbeddings(stats, raw.mu);
  const torch::Tensor z = AsTensor(table);
  const BcPolicyOptions& po = o.policy;
  std::map<std::string, double> selection;
  const absl::Time start = absl::Now();
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor policy,
      TrainSelectedBcPolicy(o, ds, z, ObservationStats(old), &selection));
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);
  if (po.group != nullptr && !po.group->is_root()) return 0;  // rank 0 writes
  const std::string policy_path = o.work_dir + "/policy.pt";
  VTE_RETURN_IF_ERROR(SaveActor(policy, policy_path));

  BundleParts parts;
  parts.manifest = old;
  ModelManifest& m = parts.manifest;
  *m.mutable_embedding_stats() = stats;
  m.set_act_policy(ModelManifest::BEHAVIOUR_CLONING);
  m.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
  m.set_act_hidden(static_cast<int32_t>(po.hidden));
  m.set_act_layers(po.layers);
  for (const auto& [role, ref] : old.files()) {
    if (role != "policy")
      parts.weight_files[role] = o.bundle_dir + "/" + ref.path();
  }
  parts.weight_files["policy"] = policy_path;
  parts.command_line = o.command_line;
  parts.dataset_path = o.dataset_path;
  parts.metrics = {old.metrics().begin(), old.metrics().end()};
  for (const auto& [key, value] : selection) parts.metrics[key] = value;
  parts.seeds["bc_policy"] = po.seed;
  parts.stage_seconds["bc_policy"] = seconds;
  return ExportBundle(parts, o.models_root,
                      o.name.empty() ? old.name() : o.name, 0);
}

absl::Status TrainKnownLevelBcPolicy(const BcPolicyExportOptions& o,
                                     const TrajectoryDataset& ds) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle,
                       LoadBundleFor(o.bundle_dir, ds));
  VTE_ASSIGN_OR_RETURN(const ConditioningTable table,
                       OneHotLevelConditioning(ds));
  const BcPolicyOptions& po = o.policy;
  const bool root = po.group == nullptr || po.group->is_root();
  if (root) VTE_RETURN_IF_ERROR(MakeDirectories(o.work_dir));
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor policy,
      TrainSelectedBcPolicy(o, ds, AsTensor(table),
                            ObservationStats(bundle->manifest()), nullptr));
  if (!root) return absl::OkStatus();
  VTE_RETURN_IF_ERROR(SaveActor(policy, o.work_dir + "/policy.pt"));
  VTE_RETURN_IF_ERROR(
      WriteConditioningCsv(o.work_dir + "/conditioning.csv", ds, table));
  vte::v1::IqLearnRunInfo info = RunInfoFromBundle(*bundle, o.bundle_dir);
  info.set_env_id(ds.attrs.env_id);
  info.set_obs_dim(ds.attrs.obs_dim);
  info.set_act_dim(ds.attrs.act_dim);
  info.set_conditioning(table.kind);
  info.set_cond_dim(table.dim);
  for (const std::string& name : ds.attrs.level_names)
    info.add_level_names(name);
  info.set_hidden_width(static_cast<int32_t>(po.hidden));
  info.set_hidden_layers(po.layers);
  info.set_dataset_path(o.dataset_path);
  info.set_command_line(o.command_line);
  return WriteTextProto(o.work_dir + "/run.pbtxt", info);
}

}  // namespace vte
