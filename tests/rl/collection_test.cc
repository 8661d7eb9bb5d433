// Level picking and dataset collection with real (small, untrained) actors.
#include "vte/rl/collection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "vte/rl/mlp.h"
#include "vte/rl/sac.h"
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

class CollectionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = ::testing::TempDir() + "/collection_test";
    fs::remove_all(root_);
    levels_ = {MakePolicy(root_ + "/low", "low", 1, -1e9, 15.0),
               MakePolicy(root_ + "/high", "high", 2, 15.0, 1e9)};
  }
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
  fs::create_directories(run + "/actors");
  vte::v1::SacConfig cfg;
  cfg.set_env("hopper");
  cfg.set_hidden_layers(2);
  cfg.set_hidden_width(16);
  ASSERT_TRUE(WriteTextProto(run + "/config.pbtxt", cfg).ok());
  std::string csv = "step,eval_return_mean,sample_return_mean\n";
  for (int k = 1; k <= 3; ++k) {
    torch::manual_seed(k);
    SquashedGaussianActor actor(11, 3, Hidden(2, 16));
    ASSERT_TRUE(SaveActor(actor, run + "/actors/actor-000000" +
                                     std::to_string(k) + "000.pt")
                    .ok());
    csv += std::to_string(k * 1000) + ",10," + std::to_string(10 * k) + "\n";
  }
  ASSERT_TRUE(WriteFileAtomically(run + "/eval.csv", csv).ok());
  PickOptions o;
  o.run_dir = run;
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
  fs::create_directories(run + "/actors");
  vte::v1::SacConfig cfg;
  cfg.set_env("hopper");
  cfg.set_hidden_layers(2);
  cfg.set_hidden_width(16);
  ASSERT_TRUE(WriteTextProto(run + "/config.pbtxt", cfg).ok());
  for (int k = 1; k <= 2; ++k) {
    torch::manual_seed(k);
    SquashedGaussianActor actor(11, 3, Hidden(2, 16));
    ASSERT_TRUE(SaveActor(actor, run + "/actors/actor-000000" +
                                     std::to_string(k) + "000.pt")
                    .ok());
  }
  ASSERT_TRUE(WriteFileAtomically(run + "/eval.csv",
                                  "step,eval_return_mean,sample_return_mean,"
                                  "sample_return_std\n1000,10,10,50\n"
                                  "2000,14,14,1\n")
                  .ok());
  PickOptions o;
  o.run_dir = run;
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

}  // namespace
}  // namespace vte
