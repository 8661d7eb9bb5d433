#include "tests/bundle/bundle_fixture.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <filesystem>
#include <vector>

#include "vte/bundle/export/bundle_export.h"

namespace vte::testing {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

vte::v1::LoveConfig TinyLoveConfig(const TinyDims& dims) {
  vte::v1::LoveConfig c;
  c.set_hidden(16);
  c.set_num_skills(dims.skills);
  c.set_state_size(4);
  c.set_boundary_conv_layers(2);
  c.set_boundary_kernel(3);
  c.set_max_segments(0);
  c.set_max_segment_length(8);
  c.set_min_segment_length(3);
  c.set_kl_z_weight(0.01);
  c.set_kl_s_weight(0.01);
  c.set_kl_m_weight(0.01);
  c.set_vq_weight(1.0);
  c.set_infocost_init(0.001);
  c.set_infocost_lr(1e-4);
  c.set_infocost_max(0.05);
  c.set_elbo_budget(0.1);
  c.set_temperature_start(1.0);
  c.set_temperature_end(0.1);
  c.set_temperature_anneal_steps(100);
  c.set_skill_temperature(0.1);
  c.set_lr(3e-3);
  c.set_grad_clip(10);
  c.set_batch_size(8);
  c.set_epochs(4);
  c.set_eval_every(4);
  c.set_stop_clustering_error(0.0);
  c.set_seed(5);
  c.set_log_every(2);
  c.set_checkpoint_every(3);
  return c;
}

vte::v1::VteConfig TinyVteConfig(vte::v1::VteConfig::Input input,
                                 const TinyDims& dims) {
  vte::v1::VteConfig c;
  c.set_input(input);
  c.set_feature_width(8);
  c.set_model_width(16);
  c.set_layers(1);
  c.set_heads(2);
  c.set_ffn_width(32);
  c.set_dropout(0.0);
  c.set_embedding_dim(dims.emb);
  c.set_decoder_hidden(16);
  c.set_decoder_layers(2);
  c.set_bc_alpha(0.5);
  c.set_kld_alpha(1.0);
  c.set_lr(3e-3);
  c.set_batch_trajectories(8);
  c.set_transitions_per_trajectory(16);
  c.set_epochs(4);
  c.set_stop_mu_change(0.0);
  c.set_patience(3);
  c.set_seed(5);
  return c;
}

vte::v1::GcpcConfig TinyGcpcConfig(bool use_return) {
  vte::v1::GcpcConfig c;
  c.set_model_width(16);
  c.set_layers(1);
  c.set_heads(2);
  c.set_ffn_width(32);
  c.set_dropout(0.0);
  c.set_decoder_layers(1);
  c.set_num_slots(2);
  c.set_slot_dim(2);
  c.set_mask_ratio(0.5);
  c.set_use_return(use_return);
  c.set_lr(3e-3);
  c.set_batch_trajectories(8);
  c.set_epochs(2);
  c.set_patience(3);
  c.set_seed(5);
  c.set_policy_hidden(16);
  c.set_policy_layers(2);
  c.set_policy_lr(1e-3);
  c.set_policy_steps(10);
  c.set_policy_batch(16);
  return c;
}

BundleModules MakeAndExportBundle(ModelManifest::Encoder encoder,
                                  bool iq_policy, const std::string& root,
                                  const std::string& name, int64_t* version,
                                  const TinyDims& dims) {
  const int kObs = dims.obs, kAct = dims.act;
  const int64_t kSkills = dims.skills, kEmb = dims.emb;
  torch::manual_seed(11);
  BundleModules mod;
  ModelManifest& m = mod.manifest;
  m.set_env_id(dims.env_id);
  m.set_obs_dim(kObs);
  m.set_act_dim(kAct);
  for (const char* n : {"low", "medium", "expert"}) m.add_level_names(n);
  m.set_encoder(encoder);
  const bool gcpc =
      encoder == ModelManifest::GCPC || encoder == ModelManifest::GCPC_NR;
  const int64_t e_dim = encoder == ModelManifest::SKILL_POOLING ? kSkills
                        : gcpc ? GcpcEmbeddingDim(TinyGcpcConfig(true))
                               : kEmb;
  m.set_embedding_dim(static_cast<int32_t>(e_dim));
  m.mutable_preprocessing()->set_time_stride(2);
  m.mutable_preprocessing()->set_max_steps(6);
  m.mutable_preprocessing()->set_standardize_observations(true);
  for (int d = 0; d < kObs; ++d) {
    m.mutable_observation_stats()->add_mean(0.1f * d);
    m.mutable_observation_stats()->add_std(0.5f + 0.25f * d);
  }
  for (int d = 0; d < e_dim; ++d) {
    m.mutable_embedding_stats()->add_mean(-0.2f + 0.1f * d);
    m.mutable_embedding_stats()->add_std(0.7f + 0.1f * d);
  }
  m.mutable_heads()->add_hidden(8);
  if (dims.heads_test_trajectories > 0) {
    m.mutable_heads()->set_test_trajectories(dims.heads_test_trajectories);
    m.mutable_heads()->set_validation_fraction(0.25);
    m.mutable_heads()->set_seed(3);
    m.mutable_heads()->set_lr(1e-3);
    m.mutable_heads()->set_batch_size(8);
    m.mutable_heads()->set_epochs(1);
  }

  const std::string staging = root + "/staging_" + name;
  fs::create_directories(staging);
  BundleParts parts;
  if (gcpc) {
    const auto cfg = TinyGcpcConfig(encoder == ModelManifest::GCPC);
    *m.mutable_gcpc() = cfg;
    mod.gcpc = Gcpc(cfg, GcpcDims{kObs, kAct});
    mod.gcpc->SetReturnStats(500.0, 100.0);
    mod.gcpc->eval();
    EXPECT_TRUE(SaveGcpc(mod.gcpc, staging + "/gcpc.pt").ok());
    parts.weight_files["gcpc"] = staging + "/gcpc.pt";
  } else if (encoder != ModelManifest::VTE_MLP) {
    *m.mutable_love() = TinyLoveConfig(dims);
    auto love = MakeLove(kObs, kAct, TinyLoveConfig(dims));
    EXPECT_TRUE(love.ok()) << love.status();
    mod.love = *love;
    mod.love->eval();
    EXPECT_TRUE(SaveLove(mod.love, staging + "/love.pt").ok());
    parts.weight_files["love"] = staging + "/love.pt";
  }
  if (encoder != ModelManifest::SKILL_POOLING && !gcpc) {
    const auto cfg = TinyVteConfig(encoder == ModelManifest::VTE
                                       ? vte::v1::VteConfig::SKILL_LOGITS
                                       : vte::v1::VteConfig::OBS_ACTION_MLP,
                                   dims);
    *m.mutable_vte() = cfg;
    mod.vte = Vte(cfg, VteDims{kObs, kAct, kSkills});
    mod.vte->eval();
    EXPECT_TRUE(SaveVte(mod.vte, staging + "/vte.pt").ok());
    parts.weight_files["vte"] = staging + "/vte.pt";
    m.set_act_policy(ModelManifest::VTE_DECODER);
    m.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
  }
  mod.classifier = Head(e_dim, std::vector<int64_t>{8}, 3);
  mod.classifier->SetInputStats(torch::rand({e_dim}) - 0.5,
                                torch::rand({e_dim}) + 0.5);
  mod.regressor = Head(e_dim, std::vector<int64_t>{8}, 1);
  mod.regressor->SetInputStats(torch::rand({e_dim}), torch::rand({e_dim}) + 1);
  mod.regressor->SetTargetStats(torch::full({1}, 500.0),
                                torch::full({1}, 100.0));
  mod.classifier->eval();
  mod.regressor->eval();
  EXPECT_TRUE(SaveHead(mod.classifier, staging + "/classifier.pt").ok());
  EXPECT_TRUE(SaveHead(mod.regressor, staging + "/regressor.pt").ok());
  parts.weight_files["classifier"] = staging + "/classifier.pt";
  parts.weight_files["regressor"] = staging + "/regressor.pt";
  if (iq_policy || gcpc) {
    m.set_act_policy(gcpc ? ModelManifest::BEHAVIOUR_CLONING
                          : ModelManifest::CONDITIONAL_IQ);
    m.set_act_conditioned_on(v1::ModelManifest::EMBEDDING);
    m.set_act_hidden(16);
    m.set_act_layers(2);
    mod.policy =
        SquashedGaussianActor(kObs + e_dim, kAct, std::vector<int64_t>{16, 16});
    mod.policy->eval();
    torch::serialize::OutputArchive archive;
    mod.policy->save(archive);
    archive.save_to(staging + "/policy.pt");
    parts.weight_files["policy"] = staging + "/policy.pt";
  }
  parts.manifest = m;
  parts.seeds["torch"] = 11;
  parts.metrics["accuracy"] = 0.5;
  parts.command_line = "bundle_test";
  auto v = ExportBundle(parts, root, name, 0);
  EXPECT_TRUE(v.ok()) << v.status();
  *version = v.ok() ? *v : 0;
  return mod;
}

}  // namespace vte::testing
