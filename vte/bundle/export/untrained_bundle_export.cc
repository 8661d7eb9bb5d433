#include "vte/bundle/export/untrained_bundle_export.h"

#include <torch/torch.h>

#include <filesystem>
#include <vector>

#include "vte/bundle/export/bundle_export.h"
#include "vte/env/tasks.h"
#include "vte/models/heads.h"
#include "vte/models/love.h"
#include "vte/models/vte.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::ModelManifest;

vte::v1::VteConfig TinyVteConfig() {
  vte::v1::VteConfig c;
  c.set_input(vte::v1::VteConfig::OBS_ACTION_MLP);
  c.set_feature_width(8);
  c.set_model_width(16);
  c.set_layers(1);
  c.set_heads(2);
  c.set_ffn_width(32);
  c.set_embedding_dim(4);
  c.set_decoder_hidden(16);
  c.set_decoder_layers(2);
  c.set_bc_alpha(0.5);
  c.set_kld_alpha(1.0);
  c.set_lr(1e-3);
  c.set_batch_trajectories(8);
  c.set_transitions_per_trajectory(8);
  c.set_epochs(1);
  c.set_patience(1);
  c.set_seed(1);
  return c;
}

// The manifest of an untrained bundle of `pipeline` for `task`.
ModelManifest UntrainedManifest(const vte::v1::PipelineConfig& pipeline,
                                const LocomotionTask& task, bool with_love) {
  const int64_t obs = task.spec.obs_dim, act = task.spec.act_dim;
  const int64_t e_dim = pipeline.vte().embedding_dim();
  ModelManifest m;
  m.set_env_id(task.spec.id);
  m.set_obs_dim(static_cast<int32_t>(obs));
  m.set_act_dim(static_cast<int32_t>(act));
  for (const char* level : {"low", "medium", "expert"})
    m.add_level_names(level);
  m.set_encoder(with_love ? ModelManifest::VTE : ModelManifest::VTE_MLP);
  m.set_embedding_dim(static_cast<int32_t>(e_dim));
  *m.mutable_preprocessing() = pipeline.preprocessing();
  for (int64_t d = 0; d < obs; ++d) {
    m.mutable_observation_stats()->add_mean(0.0f);
    m.mutable_observation_stats()->add_std(1.0f);
  }
  for (int64_t d = 0; d < e_dim; ++d) {
    m.mutable_embedding_stats()->add_mean(0.0f);
    m.mutable_embedding_stats()->add_std(1.0f);
  }
  *m.mutable_vte() = pipeline.vte();
  *m.mutable_heads() = pipeline.heads();
  m.set_act_policy(ModelManifest::VTE_DECODER);
  m.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
  if (with_love) *m.mutable_love() = pipeline.love();
  return m;
}

}  // namespace

vte::v1::PipelineConfig TinyUntrainedPipeline(const std::string& env_id) {
  vte::v1::PipelineConfig p;
  p.set_env(env_id);
  p.mutable_preprocessing()->set_time_stride(4);
  p.mutable_preprocessing()->set_max_steps(250);
  p.mutable_preprocessing()->set_standardize_observations(true);
  *p.mutable_vte() = TinyVteConfig();
  p.mutable_heads()->add_hidden(16);
  return p;
}

absl::StatusOr<int64_t> ExportUntrainedBundle(
    const vte::v1::PipelineConfig& pipeline,
    const UntrainedBundleOptions& options) {
  VTE_ASSIGN_OR_RETURN(LocomotionTask task, TaskFor(pipeline.env()));
  const int64_t obs = task.spec.obs_dim, act = task.spec.act_dim;
  const bool with_love =
      pipeline.vte().input() == vte::v1::VteConfig::SKILL_LOGITS;
  const int64_t e_dim = pipeline.vte().embedding_dim();
  torch::manual_seed(options.seed);

  BundleParts parts;
  parts.manifest = UntrainedManifest(pipeline, task, with_love);
  namespace fs = std::filesystem;
  const std::string staging =
      options.models_root + "/.untrained_" + options.name;
  std::error_code ec;
  fs::create_directories(staging, ec);
  VteDims dims{obs, act, 0};
  if (with_love) {
    VTE_ASSIGN_OR_RETURN(Love love, MakeLove(obs, act, pipeline.love()));
    love->eval();
    VTE_RETURN_IF_ERROR(SaveLove(love, staging + "/love.pt"));
    parts.weight_files["love"] = staging + "/love.pt";
    dims.num_skills = pipeline.love().num_skills();
  }
  VTE_RETURN_IF_ERROR(ValidateVteConfig(pipeline.vte()));
  Vte vte_model(pipeline.vte(), dims);
  vte_model->eval();
  VTE_RETURN_IF_ERROR(SaveVte(vte_model, staging + "/vte.pt"));
  parts.weight_files["vte"] = staging + "/vte.pt";

  const std::vector<int64_t> hidden(pipeline.heads().hidden().begin(),
                                    pipeline.heads().hidden().end());
  Head classifier(e_dim, hidden, parts.manifest.level_names_size());
  Head regressor(e_dim, hidden, 1);
  classifier->SetInputStats(torch::zeros({e_dim}), torch::ones({e_dim}));
  regressor->SetInputStats(torch::zeros({e_dim}), torch::ones({e_dim}));
  regressor->SetTargetStats(torch::full({1}, 1000.0), torch::full({1}, 500.0));
  classifier->eval();
  regressor->eval();
  VTE_RETURN_IF_ERROR(SaveHead(classifier, staging + "/classifier.pt"));
  VTE_RETURN_IF_ERROR(SaveHead(regressor, staging + "/regressor.pt"));
  parts.weight_files["classifier"] = staging + "/classifier.pt";
  parts.weight_files["regressor"] = staging + "/regressor.pt";

  parts.command_line = options.command_line;
  parts.seeds["torch"] = options.seed;
  auto exported =
      ExportBundle(parts, options.models_root, options.name, options.version);
  fs::remove_all(staging, ec);
  return exported;
}

}  // namespace vte
