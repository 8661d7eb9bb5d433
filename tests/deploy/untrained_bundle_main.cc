// vte-untrained-bundle: exports a freshly initialised (untrained) VTE model
// bundle that vte-server loads like a trained one. With --config, the
// architecture of a pipeline config (LOVE + VTE + heads, decoder policy) at
// its real sizes, for measuring the server's footprint; without, a tiny
// VTE-MLP bundle that exports in a second, for the deploy tests and for
// exercising scripts/demo.sh before trained bundles are shipped.
//   vte-untrained-bundle --env hopper --out DIR [--name hopper] [--version 1]
//   vte-untrained-bundle --config configs/pipeline_hopper.pbtxt --out DIR
#include <torch/torch.h>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "vte/bundle/export/bundle_export.h"
#include "vte/env/tasks.h"
#include "vte/models/heads.h"
#include "vte/models/love.h"
#include "vte/models/vte.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/model_config.pb.h"

namespace vte {
namespace {

using vte::v1::ModelManifest;

// The smallest sensible VTE-MLP: one 16-wide transformer block.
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

vte::v1::PipelineConfig TinyPipeline(const std::string& env_id) {
  vte::v1::PipelineConfig p;
  p.set_env(env_id);
  p.mutable_preprocessing()->set_time_stride(4);
  p.mutable_preprocessing()->set_max_steps(250);
  p.mutable_preprocessing()->set_standardize_observations(true);
  *p.mutable_vte() = TinyVteConfig();
  p.mutable_heads()->add_hidden(16);
  return p;
}

absl::StatusOr<int64_t> Export(const vte::v1::PipelineConfig& pipeline,
                               const std::string& out, const std::string& name,
                               int64_t version, uint64_t seed,
                               const std::string& command) {
  VTE_ASSIGN_OR_RETURN(LocomotionTask task, TaskFor(pipeline.env()));
  const int64_t obs = task.spec.obs_dim, act = task.spec.act_dim;
  const bool with_love =
      pipeline.vte().input() == vte::v1::VteConfig::SKILL_LOGITS;
  const int64_t e_dim = pipeline.vte().embedding_dim();
  torch::manual_seed(seed);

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
  m.set_act_conditioning("embedding");

  namespace fs = std::filesystem;
  const std::string staging = out + "/.untrained_" + name;
  std::error_code ec;
  fs::create_directories(staging, ec);
  BundleParts parts;
  VteDims dims{obs, act, 0};
  if (with_love) {
    *m.mutable_love() = pipeline.love();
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
  Head classifier(e_dim, hidden, m.level_names_size());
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

  parts.manifest = m;
  parts.command_line = command;
  parts.seeds["torch"] = seed;
  auto exported = ExportBundle(parts, out, name, version);
  fs::remove_all(staging, ec);
  return exported;
}

int Main(int argc, char** argv) {
  std::string env, config, out, name;
  int64_t version = 0, seed = 1;
  FlagSet flags;
  flags.String("env", &env, "environment id or alias (tiny bundle)");
  flags.String("config", &config,
               "pipeline config: its architecture at full size instead");
  flags.String("out", &out, "model repository root (required)");
  flags.String("name", &name, "model name (default: the env's short name)");
  flags.Int("version", &version, "version folder (0 = next free)");
  flags.Int("seed", &seed, "torch seed of the initial weights");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags(
          "vte-untrained-bundle",
          "(--env <env> | --config <pipeline.pbtxt>) --out <dir>", args, flags);
      rc >= 0) {
    return rc;
  }
  if (out.empty() || env.empty() == config.empty()) {
    std::cerr << "vte-untrained-bundle: --out and exactly one of --env / "
                 "--config are required\n";
    return 2;
  }
  vte::v1::PipelineConfig pipeline;
  if (!config.empty()) {
    auto read = ReadTextProto<vte::v1::PipelineConfig>(config);
    if (!read.ok()) {
      std::cerr << "vte-untrained-bundle: " << read.status().message() << "\n";
      return 1;
    }
    pipeline = *read;
  } else {
    pipeline = TinyPipeline(env);
  }
  auto id = CanonicalEnvId(pipeline.env());
  if (!id.ok()) {
    std::cerr << "vte-untrained-bundle: " << id.status().message() << "\n";
    return 2;
  }
  if (name.empty()) {
    name = absl::AsciiStrToLower(id->substr(0, id->find('-')));
  }
  std::string command = "vte-untrained-bundle";
  for (const std::string& a : args) absl::StrAppend(&command, " ", a);
  auto v = Export(pipeline, out, name, version, static_cast<uint64_t>(seed),
                  command);
  if (!v.ok()) {
    std::cerr << "vte-untrained-bundle: " << v.status().message() << "\n";
    return 1;
  }
  std::cout << out << "/" << name << "/" << *v << "\n";
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
