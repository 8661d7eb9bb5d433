// A behaviour-cloned policy exported into a tiny real bundle: the new
// version answers Act with it (act_policy BEHAVIOUR_CLONING), the policy
// has learned the scripted levels' actions, its loss fell, and a dataset
// of another environment is refused. Known-Abl, the same learner on the
// one-hot true level, writes a run folder that imitation-eval can read.
#include "vte/bundle/export/bc_policy_export.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/bundle/bundle_fixture.h"
#include "tests/test_util/scripted_dataset.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/rl/bc_policy.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/serving/servable.h"
#include "vte/util/csv_writer.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

// A tiny real Hopper-sized bundle of `encoder` under a fresh temporary root,
// the scripted two-level dataset, and options that clone a small policy
// from it in a second.
struct ClonedPolicyCase {
  std::string root;
  int64_t version = 0;
  TrajectoryDataset ds;
  BcPolicyExportOptions options;
};

ClonedPolicyCase MakeCase(const std::string& name,
                          ModelManifest::Encoder encoder) {
  ClonedPolicyCase s;
  s.root = ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(s.root, ec);
  testing::TinyDims dims;
  dims.obs = 11;
  dims.act = 3;
  testing::MakeAndExportBundle(encoder, false, s.root, "hopper", &s.version,
                               dims);
  s.ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 6, 1, 30);
  s.options.bundle_dir = absl::StrCat(s.root, "/hopper/", s.version);
  s.options.models_root = s.root;
  s.options.work_dir = s.root + "/work";
  s.options.policy.layers = 2;
  s.options.policy.hidden = 32;
  s.options.policy.steps = 400;
  s.options.policy.batch = 64;
  s.options.policy.lr = 3e-3;
  return s;
}

TEST(BcPolicyExportTest, NewVersionActsWithTheClonedPolicy) {
  ClonedPolicyCase setup = MakeCase("bc_policy_export", ModelManifest::VTE);
  auto& [root, version, ds, o] = setup;
  auto v = ExportBcPolicy(o, ds);
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_EQ(*v, version + 1);

  auto b = LoadBundle(absl::StrCat(root, "/hopper/", *v));
  ASSERT_TRUE(b.ok()) << b.status();
  const ModelManifest& m = (*b)->manifest();
  EXPECT_EQ(m.act_policy(), ModelManifest::BEHAVIOUR_CLONING);
  EXPECT_EQ(m.act_conditioned_on(), v1::ModelManifest::EMBEDDING);
  EXPECT_EQ(m.act_hidden(), 32);
  EXPECT_TRUE(m.files().contains("policy"));
  EXPECT_TRUE(m.files().contains("vte"));

  // Act on each level's first steps, conditioned on that episode's
  // embedding: the cloned actions follow the scripted +0.5 / -0.5 torques
  std::vector<float> emb;
  std::vector<TrajectoryInput> trajs;
  for (int e : {0, 1}) {
    trajs.push_back({ds.EpisodeObservations(e),
                     ds.EpisodeActions(e),
                     ds.episodes[e].length,
                     {}});
  }
  std::vector<float> mu, logvar;
  ASSERT_TRUE((*b)->Embed(trajs, &mu, &logvar).ok());
  double mean_action[2] = {0, 0};
  for (int e : {0, 1}) {
    const int steps = 5;
    std::vector<float> states(ds.EpisodeObservations(e).begin(),
                              ds.EpisodeObservations(e).begin() + steps * 11);
    std::vector<float> cond;
    for (int t = 0; t < steps; ++t)
      cond.insert(cond.end(), mu.begin() + e * 3, mu.begin() + e * 3 + 3);
    std::vector<float> actions;
    ASSERT_TRUE((*b)->Act(states, cond, true, 0, &actions).ok());
    ASSERT_EQ(actions.size(), static_cast<size_t>(steps * 3));
    for (float a : actions) mean_action[e] += a / actions.size();
  }
  EXPECT_GT(mean_action[0], 0.2);
  EXPECT_LT(mean_action[1], -0.2);

  auto log = CsvWriter::Read(o.work_dir + "/policy.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  ASSERT_GE(log->rows.size(), 2u);
  const int nll = log->Column("nll");
  EXPECT_LT(log->rows.back()[nll], log->rows.front()[nll]);
  fs::remove_all(root);
}

TEST(BcPolicyExportTest, KnownAblRunFolderActsByTheTrueLevel) {
  ClonedPolicyCase setup = MakeCase("bc_policy_known", ModelManifest::VTE);
  auto& [root, version, ds, o] = setup;
  o.work_dir = root + "/known";
  o.dataset_path = "scripted.h5";
  ASSERT_TRUE(TrainKnownLevelBcPolicy(o, ds).ok());
  // no new bundle version: the policy is not servable
  EXPECT_FALSE(fs::exists(absl::StrCat(root, "/hopper/", version + 1)));

  auto info = ReadIqLearnRunInfo(o.work_dir);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->conditioning(), v1::ModelManifest::ONE_HOT_LEVEL);
  EXPECT_EQ(info->cond_dim(), 2);
  EXPECT_EQ(info->obs_dim(), 11);
  EXPECT_EQ(info->hidden_width(), 32);
  EXPECT_EQ(info->bundle_version(), version);
  EXPECT_EQ(info->dataset_path(), "scripted.h5");
  auto table = ReadConditioningCsv(o.work_dir + "/conditioning.csv",
                                   info->conditioning());
  ASSERT_TRUE(table.ok()) << table.status();
  EXPECT_TRUE(ValidateConditioning(*table, ds).ok());

  auto actor = LoadActor(o.work_dir + "/policy.pt", 11 + 2, 3,
                         info->hidden_layers(), info->hidden_width());
  ASSERT_TRUE(actor.ok()) << actor.status();
  torch::NoGradGuard no_grad;
  const auto& st = info->observation_stats();
  torch::Tensor x =
      torch::tensor(std::vector<float>(ds.EpisodeObservations(0).begin(),
                                       ds.EpisodeObservations(0).begin() + 11));
  if (info->standardize_observations()) {
    x = (x - torch::tensor(
                 std::vector<float>(st.mean().begin(), st.mean().end()))) /
        torch::tensor(std::vector<float>(st.std().begin(), st.std().end()));
  }
  const torch::Tensor plus =
      (*actor)->Deterministic(torch::cat({x, torch::tensor({1.0f, 0.0f})}));
  const torch::Tensor minus =
      (*actor)->Deterministic(torch::cat({x, torch::tensor({0.0f, 1.0f})}));
  EXPECT_GT(plus.mean().item<float>(), 0.2);
  EXPECT_LT(minus.mean().item<float>(), -0.2);
  fs::remove_all(root);
}

TEST(BcPolicyExportTest, ASkillPoolingBundleGetsItsTrainingEmbeddingStats) {
  ClonedPolicyCase setup =
      MakeCase("bc_policy_pool", ModelManifest::SKILL_POOLING);
  const std::string& root = setup.root;
  const TrajectoryDataset& ds = setup.ds;
  BcPolicyExportOptions& o = setup.options;
  o.policy.steps = 50;
  // as the pipeline exports skill pooling: without embedding statistics
  const std::string manifest = o.bundle_dir + "/manifest.pbtxt";
  auto pm = ReadTextProto<ModelManifest>(manifest);
  ASSERT_TRUE(pm.ok()) << pm.status();
  pm->clear_embedding_stats();
  ASSERT_TRUE(WriteTextProto(manifest, *pm).ok());
  ASSERT_TRUE(LoadBundle(o.bundle_dir).ok());
  auto v = ExportBcPolicy(o, ds);
  ASSERT_TRUE(v.ok()) << v.status();
  auto b = LoadBundle(absl::StrCat(root, "/hopper/", *v));
  ASSERT_TRUE(b.ok()) << b.status();
  const ModelManifest& m = (*b)->manifest();
  EXPECT_EQ(m.act_policy(), ModelManifest::BEHAVIOUR_CLONING);
  ASSERT_EQ(m.embedding_stats().std_size(), m.embedding_dim());
  for (float sd : m.embedding_stats().std()) EXPECT_GT(sd, 0.0f);
  std::vector<float> actions;
  const std::vector<float> state(ds.EpisodeObservations(0).begin(),
                                 ds.EpisodeObservations(0).begin() + 11);
  const std::vector<float> cond(m.embedding_stats().mean().begin(),
                                m.embedding_stats().mean().end());
  ASSERT_TRUE((*b)->Act(state, cond, true, 0, &actions).ok());
  EXPECT_EQ(actions.size(), 3u);
  fs::remove_all(root);
}

TEST(BcPolicyExportTest, ModelSelectionReturnsTheBestScoredWeights) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 3, 0, 20);
  const torch::Tensor cond = torch::eye(2).index_select(
      0, torch::tensor({0, 0, 0, 1, 1, 1}, torch::kInt64));
  ASSERT_EQ(cond.size(0), ds.num_episodes());
  const torch::Tensor probe = torch::ones({1, 13});
  // scores 3, 1, 2 for the policies after steps 50, 100, 150: the second
  // must come back, recognised by its action on a fixed input
  std::vector<torch::Tensor> seen;
  BcPolicyOptions po;
  po.hidden = 16;
  po.steps = 150;
  po.batch = 32;
  po.lr = 1e-2;
  po.select_every = 50;
  po.score = [&](SquashedGaussianActor& p) -> absl::StatusOr<double> {
    EXPECT_FALSE(p->is_training());
    seen.push_back(p->Deterministic(probe).detach().clone());
    constexpr double kScores[] = {3.0, 1.0, 2.0};
    return kScores[seen.size() - 1];
  };
  BcSelection selection;
  auto policy =
      TrainBcPolicy(ds, {0, 1, 2, 3, 4, 5}, cond, nullptr, po, &selection);
  ASSERT_TRUE(policy.ok()) << policy.status();
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(selection.step, 100);
  EXPECT_DOUBLE_EQ(selection.score, 1.0);
  torch::NoGradGuard no_grad;
  const torch::Tensor back = (*policy)->Deterministic(probe);
  EXPECT_TRUE(torch::allclose(back, seen[1]));
  EXPECT_FALSE(torch::allclose(seen[1], seen[2]));  // the weights moved on
}

// Actions beyond [-1, 1] (Pusher's box is [-2, 2]) are learned inside the
// box; without it a tanh policy could not reach them.
TEST(BcPolicyExportTest, ClonesActionsInTheTasksActionBox) {
  TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5}, {"plus"}, 3, 0, 20);
  for (float& a : ds.actions) a = 1.5f;
  const torch::Tensor cond = torch::ones({ds.num_episodes(), 1});
  BcPolicyOptions po;
  po.hidden = 16;
  po.steps = 300;
  po.batch = 32;
  po.lr = 1e-2;
  po.action_low.assign(3, -2.0);
  po.action_high.assign(3, 2.0);
  auto policy = TrainBcPolicy(ds, {0, 1, 2}, cond, nullptr, po);
  ASSERT_TRUE(policy.ok()) << policy.status();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::cat(
      {torch::from_blob(const_cast<float*>(ds.EpisodeObservations(0).data()),
                        {1, 11})
           .clone(),
       torch::ones({1, 1})},
      -1);
  const torch::Tensor a = (*policy)->Deterministic(x);
  // (a unit-box policy could not exceed 1)
  EXPECT_GT(a.min().item<float>(), 1.2f);
  EXPECT_LT(a.max().item<float>(), 1.8f);
}

TEST(BcPolicyExportTest, ValidationDemosSelectByClosedLoopImitation) {
  ClonedPolicyCase setup = MakeCase("bc_policy_select", ModelManifest::VTE);
  BcPolicyExportOptions& o = setup.options;
  o.policy.steps = 200;
  o.policy.select_every = 100;
  o.validation_demos_per_level = 2;
  auto v = ExportBcPolicy(o, setup.ds);
  ASSERT_TRUE(v.ok()) << v.status();
  auto b = LoadBundle(absl::StrCat(setup.root, "/hopper/", *v));
  ASSERT_TRUE(b.ok()) << b.status();
  const auto& metrics = (*b)->manifest().metrics();
  ASSERT_TRUE(metrics.contains("bc_selected_step"));
  ASSERT_TRUE(metrics.contains("bc_validation_imitation_error"));
  const double step = metrics.at("bc_selected_step");
  EXPECT_TRUE(step == 100 || step == 200) << step;
  EXPECT_GE(metrics.at("bc_validation_imitation_error"), 0.0);
  auto log = CsvWriter::Read(o.work_dir + "/policy_selection.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  ASSERT_EQ(log->rows.size(), 2u);
  const int score = log->Column("score");
  EXPECT_NEAR(metrics.at("bc_validation_imitation_error"),
              std::min(log->rows[0][score], log->rows[1][score]), 1e-6);

  // holding out every training episode leaves nothing to clone
  o.validation_demos_per_level = 6;
  EXPECT_EQ(ExportBcPolicy(o, setup.ds).status().code(),
            absl::StatusCode::kInvalidArgument);
  fs::remove_all(setup.root);
}

TEST(BcPolicyExportTest, RefusesADatasetOfAnotherEnvironment) {
  const std::string root =
      ::testing::TempDir() + "/bc_policy_refuse_" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(root, ec);
  int64_t version = 0;
  testing::MakeAndExportBundle(ModelManifest::VTE, false, root, "tiny",
                               &version);  // 5 / 2 dims
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5}, {"plus"}, 2, 0, 10);
  BcPolicyExportOptions o;
  o.bundle_dir = absl::StrCat(root, "/tiny/", version);
  o.models_root = root;
  o.work_dir = root + "/work";
  auto v = ExportBcPolicy(o, ds);
  EXPECT_EQ(v.status().code(), absl::StatusCode::kInvalidArgument);
  fs::remove_all(root, ec);
}

}  // namespace
}  // namespace vte
