// Level picking and dataset collection with real (small, untrained) actors.
#include "vte/datagen/collection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "absl/strings/str_format.h"
#include "vte/nn/mlp.h"
#include "vte/rl/sac.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

// A policy folder with a freshly initialised actor (seeded) and a band.
LevelPolicy MakePolicy(const std::string& dir, const std::string& level,
                       int seed, double lo, double hi) {
  fs::create_directories(dir);
  torch::manual_seed(seed);
  SquashedGaussianActor actor(11, 3, Hidden(2, 16));
  EXPECT_TRUE(SaveActor(actor, dir + "/actor.pt").ok());
  vte::v1::PolicyManifest m;
  m.set_env_id("Hopper-v4");
  m.set_level(level);
  m.set_hidden_layers(2);
  m.set_hidden_width(16);
  m.set_band_low(lo);
  m.set_band_high(hi);
  m.set_actor_fnv1a64(Fnv1a64(*ReadFile(dir + "/actor.pt")));
  EXPECT_TRUE(WriteTextProto(dir + "/manifest.pbtxt", m).ok());
  auto p = ReadLevelPolicy(level, dir);
  EXPECT_TRUE(p.ok()) << p.status();
  return *p;
}

// A fake SAC run for PickLevels: Hopper, 2 x 16 actors (seeded by step /
// 1000) saved at `steps`, and `eval_csv` as its evaluation log.
void WriteFakeSacRun(const std::string& run, const std::vector<int>& steps,
                     const std::string& eval_csv, uint64_t seed = 0) {
  fs::create_directories(run + "/actors");
  vte::v1::SacConfig cfg;
  cfg.mutable_off_policy()->set_env("hopper");
  cfg.mutable_off_policy()->set_seed(seed);
  cfg.mutable_off_policy()->set_hidden_layers(2);
  cfg.mutable_off_policy()->set_hidden_width(16);
  ASSERT_TRUE(WriteTextProto(run + "/config.pbtxt", cfg).ok());
  for (int step : steps) {
    torch::manual_seed(step / 1000);
    SquashedGaussianActor actor(11, 3, Hidden(2, 16));
    ASSERT_TRUE(
        SaveActor(actor, absl::StrFormat("%s/actors/actor-%010d.pt", run, step))
            .ok());
  }
  ASSERT_TRUE(WriteFileAtomically(run + "/eval.csv", eval_csv).ok());
}

class CollectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // one folder per test: ctest runs the cases as parallel processes
    root_ = ::testing::TempDir() + "/collection_test_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(root_);
    levels_ = {MakePolicy(root_ + "/low", "low", 1, -1e9, 15.0),
               MakePolicy(root_ + "/high", "high", 2, 15.0, 1e9)};
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string root_;
  std::vector<LevelPolicy> levels_;
};

TEST_F(CollectionTest, DeterministicGivenTheSeedAndRespectsBandsAndSplits) {
  CollectOptions o;
  o.train_episodes = 6;
  o.demo_episodes = 2;
  o.num_envs = 4;
  o.seed = 5;
  o.progress = false;
  auto a = CollectLevels(levels_, o);
  auto b = CollectLevels(levels_, o);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->observations, b->observations);
  EXPECT_EQ(a->actions, b->actions);
  ASSERT_EQ(a->num_episodes(), 16);
  EXPECT_TRUE(a->Validate().ok());
  int demos = 0;
  for (const auto& e : a->episodes) {
    const auto& m = levels_[e.level].manifest;
    EXPECT_GT(e.ret, m.band_low());
    EXPECT_LT(e.ret, m.band_high());
    demos += e.split;
  }
  EXPECT_EQ(demos, 4);
  EXPECT_EQ(a->attrs.level_names, (std::vector<std::string>{"low", "high"}));

  o.seed = 6;
  auto c = CollectLevels(levels_, o);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->observations, c->observations);
}

TEST_F(CollectionTest, RefusesOverlappingBandsAndTamperedActors) {
  auto overlapping = levels_;
  overlapping[1].manifest.set_band_low(10.0);
  CollectOptions o;
  o.progress = false;
  auto s = CollectLevels(overlapping, o).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), ::testing::HasSubstr("overlap"));

  ASSERT_TRUE(
      WriteFileAtomically(root_ + "/low/actor.pt", "not an actor").ok());
  auto tampered = ReadLevelPolicy("low", root_ + "/low");
  EXPECT_EQ(tampered.status().code(), absl::StatusCode::kDataLoss);
}

TEST_F(CollectionTest, AnUnreachableBandGivesUpWithAClearError) {
  levels_[0].manifest.set_band_low(5000);
  levels_[0].manifest.set_band_high(6000);
  CollectOptions o;
  o.train_episodes = 2;
  o.demo_episodes = 0;
  o.max_attempts_per_level = 20;
  o.progress = false;
  auto s = CollectLevels({levels_[0]}, o).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(s.message(), ::testing::HasSubstr("band"));
}

TEST_F(CollectionTest, PickLevelsChoosesTheClosestActorsWithDisjointBands) {
  // a fake SAC run: three evaluated actors with known sampled returns
  const std::string run = root_ + "/run";
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      run, {1000, 2000, 3000},
      "step,eval_return_mean,sample_return_mean\n1000,10,10\n2000,10,20\n"
      "3000,10,30\n"));
  PickOptions o;
  o.run_dirs = {run};
  o.targets = {{"low", 10}, {"high", 30}};
  o.sample_episodes = 4;
  o.candidates = 1;
  auto picked = PickLevels(o, root_ + "/picked");
  ASSERT_TRUE(picked.ok()) << picked.status();
  ASSERT_EQ(picked->size(), 2u);
  EXPECT_EQ((*picked)[0].training_steps(), 1000);
  EXPECT_EQ((*picked)[1].training_steps(), 3000);
  const auto& a = (*picked)[0];
  const auto& b = (*picked)[1];
  EXPECT_TRUE(a.band_high() <= b.band_low() || b.band_high() <= a.band_low());
  EXPECT_TRUE(ReadLevelPolicy("low", root_ + "/picked/low").ok());
}

TEST_F(CollectionTest, PickLevelsStdWeightPrefersConsistentActors) {
  // step 1000 is closest to the target on average but erratic; step 2000 is
  // a little off and steady
  const std::string run = root_ + "/run_std";
  ASSERT_NO_FATAL_FAILURE(
      WriteFakeSacRun(run, {1000, 2000},
                      "step,eval_return_mean,sample_return_mean,"
                      "sample_return_std\n1000,10,10,50\n2000,14,14,1\n"));
  PickOptions o;
  o.run_dirs = {run};
  o.targets = {{"expert", 10}};
  o.sample_episodes = 2;
  o.candidates = 1;  // the logged score alone decides
  auto closest = PickLevels(o, root_ + "/picked_mean");
  ASSERT_TRUE(closest.ok()) << closest.status();
  EXPECT_EQ((*closest)[0].training_steps(), 1000);
  o.std_weight = 1.0;
  auto steady = PickLevels(o, root_ + "/picked_steady");
  ASSERT_TRUE(steady.ok()) << steady.status();
  EXPECT_EQ((*steady)[0].training_steps(), 2000);
}

TEST_F(CollectionTest,
       PickLevelsDetWeightPrefersActorsThatActAlikeDeterministically) {
  // step 1000's sampled return is on the target but its mean action is
  // erratic (a cheetah that flips); step 2000 is a little off and behaves
  // the same both ways
  const std::string run = root_ + "/run_det";
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      run, {1000, 2000},
      "step,eval_return_mean,eval_return_std,sample_return_mean,"
      "sample_return_std\n1000,10,50,10,1\n2000,14,1,14,1\n"));
  PickOptions o;
  o.run_dirs = {run};
  o.targets = {{"low", 10}};
  o.sample_episodes = 3;
  o.candidates = 1;
  o.std_weight = 1.0;
  auto sampled_only = PickLevels(o, root_ + "/picked_sampled");
  ASSERT_TRUE(sampled_only.ok()) << sampled_only.status();
  EXPECT_EQ((*sampled_only)[0].training_steps(), 1000);
  o.det_weight = 1.0;
  auto alike = PickLevels(o, root_ + "/picked_alike");
  ASSERT_TRUE(alike.ok()) << alike.status();
  const vte::v1::PolicyManifest& m = (*alike)[0];
  EXPECT_EQ(m.training_steps(), 2000);

  // the manifest's deterministic returns are the actor's own, measured on
  // the sampled episodes' reset seeds
  auto actor = LoadActor(run + "/actors/actor-0000002000.pt", 11, 3, 2, 16);
  ASSERT_TRUE(actor.ok()) << actor.status();
  torch::InferenceMode inference;
  auto det = RunEpisodes("Hopper-v4", 3, 77, [&](const torch::Tensor& x) {
    return (*actor)->Deterministic(x);
  });
  ASSERT_TRUE(det.ok()) << det.status();
  EXPECT_DOUBLE_EQ(m.det_return_mean(), det->mean_return());
  EXPECT_DOUBLE_EQ(m.det_return_std(), det->std_return());

  o.det_weight = -1;
  EXPECT_EQ(PickLevels(o, root_ + "/bad").status().code(),
            absl::StatusCode::kInvalidArgument);
  o.det_weight = 0;
  o.candidates = 0;
  EXPECT_EQ(PickLevels(o, root_ + "/bad").status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(CollectionTest, PickLevelsTakesCandidatesFromSeveralRunsOfOneTask) {
  // a run evaluated every 2000 steps and a re-run of its start evaluated
  // every 1000: both runs' actors are candidates, the shared step once
  const std::string fine = root_ + "/fine", full = root_ + "/full";
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      fine, {1000, 2000},
      "step,eval_return_mean,sample_return_mean\n1000,5,5\n2000,21,21\n", 3));
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      full, {2000, 4000},
      "step,eval_return_mean,sample_return_mean\n2000,99,99\n4000,40,40\n", 3));
  PickOptions o;
  o.run_dirs = {fine, full};
  o.targets = {{"low", 20}, {"high", 41}};
  o.sample_episodes = 2;
  o.candidates = 1;
  auto picked = PickLevels(o, root_ + "/picked_runs");
  ASSERT_TRUE(picked.ok()) << picked.status();
  // step 2000 as the fine run logged it (21, not the full run's 99)
  EXPECT_EQ((*picked)[0].training_steps(), 2000);
  EXPECT_EQ((*picked)[0].source_run(), fine);
  EXPECT_EQ((*picked)[0].eval_return(), 21);
  EXPECT_EQ((*picked)[1].training_steps(), 4000);
  EXPECT_EQ((*picked)[1].source_run(), full);
  auto copied = ReadFile(root_ + "/picked_runs/high/actor.pt");
  auto source = ReadFile(full + "/actors/actor-0000004000.pt");
  ASSERT_TRUE(copied.ok() && source.ok());
  EXPECT_EQ(*copied, *source);

  // a run of another seed adds its actors (its step 2000 too), recorded
  // with its seed; one of other widths is refused
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      root_ + "/other", {2000, 3000},
      "step,eval_return_mean,sample_return_mean\n2000,60,60\n3000,41,41\n", 4));
  o.run_dirs = {fine, root_ + "/other"};
  const auto other = PickLevels(o, root_ + "/picked_other");
  ASSERT_TRUE(other.ok()) << other.status();
  EXPECT_EQ((*other)[0].source_run(), fine);
  EXPECT_EQ((*other)[0].seed(), 3);
  EXPECT_EQ((*other)[1].training_steps(), 3000);
  EXPECT_EQ((*other)[1].seed(), 4);
  vte::v1::SacConfig wide;
  wide.mutable_off_policy()->set_env("hopper");
  wide.mutable_off_policy()->set_hidden_layers(2);
  wide.mutable_off_policy()->set_hidden_width(32);
  ASSERT_TRUE(WriteTextProto(root_ + "/other/config.pbtxt", wide).ok());
  const auto refused = PickLevels(o, root_ + "/picked_wide");
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(refused.status().message(), ::testing::HasSubstr("run_dirs"));
  o.run_dirs = {};
  EXPECT_EQ(PickLevels(o, root_ + "/picked_none").status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Fixed bands: each is its target +- the given half-width, whatever the
// picked actor measured.
TEST_F(CollectionTest, PickLevelsFixedBandsAreCentredOnTheTargets) {
  const std::string run = root_ + "/run";
  ASSERT_NO_FATAL_FAILURE(WriteFakeSacRun(
      run, {1000, 2000, 3000},
      "step,eval_return_mean,sample_return_mean\n1000,10,10\n2000,10,20\n"
      "3000,10,30\n"));
  PickOptions o;
  o.run_dirs = {run};
  o.targets = {{"low", 10}, {"high", 30}};
  o.band_half_widths = {2.5, 4.0};
  o.sample_episodes = 4;
  o.candidates = 3;
  auto picked = PickLevels(o, root_ + "/picked_banded");
  ASSERT_TRUE(picked.ok()) << picked.status();
  EXPECT_DOUBLE_EQ((*picked)[0].band_low(), 7.5);
  EXPECT_DOUBLE_EQ((*picked)[0].band_high(), 12.5);
  EXPECT_DOUBLE_EQ((*picked)[1].band_low(), 26.0);
  EXPECT_DOUBLE_EQ((*picked)[1].band_high(), 34.0);
  o.band_half_widths = {2.5};
  EXPECT_EQ(PickLevels(o, root_ + "/picked_short").status().code(),
            absl::StatusCode::kInvalidArgument);
  o.band_half_widths = {2.5, 0.0};
  EXPECT_EQ(PickLevels(o, root_ + "/picked_zero").status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace vte
