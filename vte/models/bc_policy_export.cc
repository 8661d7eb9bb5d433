#include "vte/models/bc_policy_export.h"

#include <torch/torch.h>

#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "vte/models/bundle.h"
#include "vte/models/bundle_evaluation.h"
#include "vte/models/bundle_export.h"
#include "vte/rl/sac.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {

using vte::v1::ModelManifest;

absl::StatusOr<int64_t> ExportBcPolicy(const BcPolicyExportOptions& o,
                                       const TrajectoryDataset& ds) {
  VTE_ASSIGN_OR_RETURN(std::unique_ptr<Bundle> bundle,
                       Bundle::Load(o.bundle_dir));
  const ModelManifest& old = bundle->manifest();
  if (old.env_id() != ds.attrs.env_id || old.obs_dim() != ds.attrs.obs_dim ||
      old.act_dim() != ds.attrs.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(o.bundle_dir, " is a model of ", old.env_id(),
                     ", the dataset is of ", ds.attrs.env_id));
  }
  const int dim = old.embedding_dim();
  if (old.embedding_stats().mean_size() != dim ||
      old.embedding_stats().std_size() != dim) {
    return absl::FailedPreconditionError(
        absl::StrCat(o.bundle_dir,
                     ": the manifest has no embedding_stats, which the "
                     "policy's conditioning is z-scored with"));
  }
  // the conditioning exactly as Act will compute it: raw posterior mean,
  // z-scored with the manifest's statistics
  VTE_ASSIGN_OR_RETURN(DatasetEmbeddings raw,
                       EmbedDataset(*bundle, ds, /*batch_size=*/16));
  torch::Tensor z =
      torch::from_blob(raw.mu.data(), {ds.num_episodes(), dim}).clone();
  const auto& st = old.embedding_stats();
  z = ((z -
        torch::tensor(std::vector<float>(st.mean().begin(), st.mean().end()))) /
       torch::tensor(std::vector<float>(st.std().begin(), st.std().end())))
          .contiguous();
  std::vector<int> train;
  for (int e = 0; e < ds.num_episodes(); ++e)
    if (ds.episodes[e].split == 0) train.push_back(e);

  BcPolicyOptions po = o.policy;
  po.out_dir = o.work_dir;
  const absl::Time start = absl::Now();
  VTE_ASSIGN_OR_RETURN(
      SquashedGaussianActor policy,
      TrainBcPolicy(ds, train, z,
                    old.preprocessing().standardize_observations()
                        ? &old.observation_stats()
                        : nullptr,
                    po));
  const double seconds = absl::ToDoubleSeconds(absl::Now() - start);
  const std::string policy_path = o.work_dir + "/policy.pt";
  VTE_RETURN_IF_ERROR(SaveActor(policy, policy_path));

  BundleParts parts;
  parts.manifest = old;
  ModelManifest& m = parts.manifest;
  m.set_act_policy(ModelManifest::BEHAVIOUR_CLONING);
  m.set_act_conditioning("embedding");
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
  parts.seeds["bc_policy"] = po.seed;
  parts.stage_seconds["bc_policy"] = seconds;
  return ExportBundle(parts, o.models_root,
                      o.name.empty() ? old.name() : o.name, 0);
}

}  // namespace vte
