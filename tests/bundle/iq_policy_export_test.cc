// Exporting a conditional IQ-Learn run into a bundle: a tiny real bundle
// conditions a short run, the export writes a new version that
// LoadBundle accepts, whose Act is the run's actor on the standardised
// state and the z-scored embedding (or, Known-Abl, the classifier's one-hot
// level), and a bundle with another encoder is refused.
#include "vte/bundle/export/iq_policy_export.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>

#include "tests/bundle/bundle_fixture.h"
#include "tests/test_util/scripted_dataset.h"
#include "vte/bundle/policy_conditioning.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/serving/servable.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::IqLearnConfig;
using vte::v1::ModelManifest;

IqLearnConfig TinyConfig() {
  IqLearnConfig c;
  c.mutable_off_policy()->set_env("hopper");
  c.mutable_off_policy()->set_seed(2);
  c.mutable_off_policy()->set_total_steps(400);
  c.mutable_off_policy()->set_learning_starts(100);
  c.mutable_off_policy()->set_hidden_width(16);
  c.mutable_off_policy()->set_hidden_layers(2);
  c.mutable_off_policy()->set_batch_size(16);
  c.mutable_off_policy()->set_actor_lr(1e-3);
  c.mutable_off_policy()->set_critic_lr(1e-3);
  c.set_temperature(0.01);
  c.mutable_off_policy()->set_gamma(0.99);
  c.mutable_off_policy()->set_tau(0.005);
  c.set_critic_loss(IqLearnConfig::VALUE);
  c.set_regularizer_alpha(0.5);
  c.mutable_off_policy()->set_buffer_capacity(1000);
  c.mutable_off_policy()->set_updates_per_step(1);
  c.set_actor_update_frequency(1);
  c.set_expert_episodes(IqLearnConfig::DEMONSTRATIONS);
  c.mutable_off_policy()->set_eval_every(400);
  c.set_eval_episodes_per_demo(1);
  c.mutable_off_policy()->set_checkpoint_every(400);
  c.mutable_off_policy()->set_keep_checkpoints(1);
  c.mutable_off_policy()->set_torch_threads(1);
  return c;
}

class IqPolicyExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetComputeThreads(1);
    root_ =
        ::testing::TempDir() + "/iq_export_test_" + std::to_string(::getpid());
    fs::remove_all(root_);
    fs::create_directories(root_);
    ds_ = testing::ScriptedHopperDataset({0.5, 0.0, -0.5},
                                         {"low", "medium", "expert"}, 3, 1, 30);
    int64_t v = 0;
    mod_ = testing::MakeAndExportBundle(ModelManifest::VTE_MLP, false, root_,
                                        "hopper", &v, dims_);
    ASSERT_EQ(v, 1);
    bundle_dir_ = root_ + "/hopper/1";
    auto b = LoadBundle(bundle_dir_);
    ASSERT_TRUE(b.ok()) << b.status();
    bundle_ = std::move(*b);
  }
  void TearDown() override { fs::remove_all(root_); }

  // A short run conditioned as `kind` says; returns its folder.
  std::string Train(ActConditioning kind) {
    IqLearnInputs in;
    in.dataset = &ds_;
    in.info = RunInfoFromBundle(*bundle_, bundle_dir_);
    auto table = kind == v1::ModelManifest::EMBEDDING
                     ? EmbeddingConditioning(*bundle_, ds_)
                     : OneHotLevelConditioning(ds_);
    EXPECT_TRUE(table.ok()) << table.status();
    in.conditioning = *table;
    const std::string dir = root_ + "/run_" + ActConditioningName(kind);
    IqLearnRunOptions o;
    o.out_dir = dir;
    o.progress = false;
    const absl::Status s = TrainIqLearn(TinyConfig(), in, o);
    EXPECT_TRUE(s.ok()) << s;
    return dir;
  }

  // The run's actor applied as the bundle should: standardised state,
  // conditioning `cond`.
  torch::Tensor DirectActions(const std::string& run, const torch::Tensor& x,
                              const torch::Tensor& cond) {
    auto actor = LoadActor(run + "/policy.pt", 11 + cond.size(1), 3, 2, 16);
    EXPECT_TRUE(actor.ok()) << actor.status();
    const auto& st = bundle_->manifest().observation_stats();
    const auto mean =
        torch::tensor(std::vector<float>(st.mean().begin(), st.mean().end()));
    const auto sd =
        torch::tensor(std::vector<float>(st.std().begin(), st.std().end()));
    torch::NoGradGuard no_grad;
    return (*actor)->Deterministic(torch::cat({(x - mean) / sd, cond}, -1));
  }

  testing::TinyDims dims_{"Hopper-v4", 11, 3, 4, 3};
  std::string root_, bundle_dir_;
  TrajectoryDataset ds_;
  testing::BundleModules mod_;
  std::unique_ptr<Bundle> bundle_;
};

TEST_F(IqPolicyExportTest, NewVersionActsWithTheRunsPolicyOnTheEmbedding) {
  const std::string run = Train(v1::ModelManifest::EMBEDDING);
  IqPolicyExportOptions o;
  o.bundle_dir = bundle_dir_;
  o.run_dir = run;
  o.models_root = root_;
  o.command_line = "iq_policy_export_test";
  o.metrics["imitation_rel_error"] = 0.5;
  auto v = ExportIqPolicy(o);
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_EQ(*v, 2);
  auto b = LoadBundle(root_ + "/hopper/2");
  ASSERT_TRUE(b.ok()) << b.status();
  const ModelManifest& m = (*b)->manifest();
  EXPECT_EQ(m.act_policy(), ModelManifest::CONDITIONAL_IQ);
  EXPECT_EQ(m.act_conditioned_on(), v1::ModelManifest::EMBEDDING);
  EXPECT_EQ(m.act_hidden(), 16);
  EXPECT_EQ(m.act_layers(), 2);
  EXPECT_EQ(m.files().count("policy"), 1u);
  EXPECT_EQ(m.files().count("vte"), 1u);
  EXPECT_EQ(m.metrics().at("imitation_rel_error"), 0.5);
  EXPECT_EQ(m.metrics().at("accuracy"), 0.5);  // kept from version 1
  EXPECT_EQ(m.provenance().seeds().at("iq_learn"), 2u);

  // Act = the run's actor on (standardised state, z-scored embedding)
  auto all = EmbedDataset(**b, ds_, 16);
  ASSERT_TRUE(all.ok()) << all.status();
  const std::vector<float> raw_mu(all->mu.begin(), all->mu.begin() + 4 * 3);
  const auto x =
      torch::tensor(std::vector<float>(ds_.observations.begin(),
                                       ds_.observations.begin() + 4 * 11))
          .reshape({4, 11});
  std::vector<float> served, decoder;
  ASSERT_TRUE((*b)->Act(absl::MakeConstSpan(x.data_ptr<float>(), 44), raw_mu,
                        true, 0, &served)
                  .ok());
  const auto z = torch::tensor(ZScoreEmbeddings(m.embedding_stats(), raw_mu))
                     .reshape({4, 3});
  const auto direct = DirectActions(run, x, z);
  for (int i = 0; i < 12; ++i)
    EXPECT_NEAR(served[i], direct.reshape({-1})[i].item<float>(), 1e-5) << i;
  // ...which is not what version 1 (the VTE decoder) answers
  ASSERT_TRUE(bundle_
                  ->Act(absl::MakeConstSpan(x.data_ptr<float>(), 44), raw_mu,
                        true, 0, &decoder)
                  .ok());
  EXPECT_NE(served, decoder);
}

TEST_F(IqPolicyExportTest, KnownAblServesTheClassifiersLevel) {
  const std::string run = Train(v1::ModelManifest::ONE_HOT_LEVEL);
  IqPolicyExportOptions o;
  o.bundle_dir = bundle_dir_;
  o.run_dir = run;
  o.models_root = root_;
  auto v = ExportIqPolicy(o);
  ASSERT_TRUE(v.ok()) << v.status();
  auto b = LoadBundle(absl::StrCat(root_, "/hopper/", *v));
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_EQ((*b)->manifest().act_conditioned_on(),
            v1::ModelManifest::ONE_HOT_LEVEL);
  const auto e = torch::randn({5, 3});
  const auto x = torch::randn({5, 11});
  std::vector<float> served;
  ASSERT_TRUE((*b)->Act(absl::MakeConstSpan(x.data_ptr<float>(), 55),
                        absl::MakeConstSpan(e.data_ptr<float>(), 15), true, 0,
                        &served)
                  .ok());
  torch::NoGradGuard no_grad;
  const auto level = mod_.classifier->forward(e).argmax(-1);
  const auto direct =
      DirectActions(run, x, torch::one_hot(level, 3).to(torch::kFloat32));
  for (int i = 0; i < 15; ++i)
    EXPECT_NEAR(served[i], direct.reshape({-1})[i].item<float>(), 1e-5) << i;
}

TEST_F(IqPolicyExportTest, RefusesABundleWithAnotherEncoder) {
  const std::string run = Train(v1::ModelManifest::EMBEDDING);
  int64_t v = 0;
  testing::MakeAndExportBundle(ModelManifest::VTE, false, root_, "other", &v,
                               dims_);
  IqPolicyExportOptions o;
  o.bundle_dir = root_ + "/other/1";
  o.run_dir = run;
  o.models_root = root_;
  auto s = ExportIqPolicy(o);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.status().message(), ::testing::HasSubstr("encoder"));
  EXPECT_FALSE(fs::exists(root_ + "/other/2"));
  // and a run that has not finished (no policy.pt) is refused too
  fs::remove(run + "/policy.pt");
  o.bundle_dir = bundle_dir_;
  EXPECT_EQ(ExportIqPolicy(o).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace vte
