// The OOD episode sets on the real Hopper environment: which sets the
// options ask for, that every policy file is read before any episode runs,
// and the rolled-out episodes (seeds, policy names, the set descriptions).
#include "vte/eval/ood_sets.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/eval/ood_evaluation.h"

namespace vte {
namespace {

using ::testing::HasSubstr;

const std::string kLevelPolicies =
    std::string(VTE_SOURCE_DIR) + "/artifacts/level-policies/hopper";

vte::v1::ModelManifest HopperManifest() {
  vte::v1::ModelManifest m;
  m.set_env_id("Hopper-v4");
  m.set_obs_dim(11);
  m.set_act_dim(3);
  for (const char* level : {"low", "medium", "expert"})
    m.add_level_names(level);
  return m;
}

DatasetAttributes HopperAttributes() {
  DatasetAttributes a;
  a.env_id = "Hopper-v4";
  a.obs_dim = 11;
  a.act_dim = 3;
  a.level_names = {"low", "medium", "expert"};
  a.creator = "the training dataset";
  return a;
}

// The random policy draws in the task's action box (Pusher's is [-2, 2]),
// as the dataset's policies act, not in a fixed [-1, 1].
TEST(OodSetsTest, TheRandomPolicyDrawsInTheActionBox) {
  const ActionBox box{{-2, -2, -0.1}, {2, 2, 0.1}};
  StepPolicy policy = UniformRandomPolicy(box, 3, 7);
  std::vector<double> a;
  double widest = 0;
  for (int k = 0; k < 200; ++k) {
    policy({}, &a);
    ASSERT_EQ(a.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(a[i], box.low[i]);
      EXPECT_LE(a[i], box.high[i]);
    }
    widest = std::max(widest, std::abs(a[0]));
  }
  EXPECT_GT(widest, 1.5);  // reaches beyond the unit box
  StepPolicy unit = UniformRandomPolicy({}, 2, 7);
  unit({}, &a);
  EXPECT_LE(std::abs(a[0]), 1.0);
}

TEST(OodSetsTest, TheRandomPolicySetAlone) {
  OodSetOptions o;
  o.episodes = 2;
  o.seed = 5;
  auto sources = LoadOodSetSources(HopperManifest(), o);
  ASSERT_TRUE(sources.ok()) << sources.status();
  ASSERT_EQ(sources->size(), 1u);
  EXPECT_EQ((*sources)[0].name, "random_policy");
  auto sets =
      RollOutOodSets("Hopper-v4", std::move(*sources), HopperAttributes());
  ASSERT_TRUE(sets.ok()) << sets.status();
  ASSERT_EQ(sets->size(), 1u);
  const OodSet& s = (*sets)[0];
  EXPECT_EQ(s.name, "random_policy");
  EXPECT_EQ(s.description, "uniform random actions");
  EXPECT_EQ(s.episodes.attrs.creator, "the training dataset");
  ASSERT_EQ(s.episodes.num_episodes(), 2);
  for (int e = 0; e < 2; ++e) {
    EXPECT_EQ(s.episodes.episodes[e].seed, 5 + e);
    EXPECT_EQ(s.episodes.episodes[e].level, -1);
    EXPECT_EQ(s.episodes.episodes[e].policy, "uniform random");
    EXPECT_GT(s.episodes.episodes[e].length, 0);
  }
}

TEST(OodSetsTest, AMissingPolicyFileIsRefusedBeforeAnyRollout) {
  OodSetOptions o;
  o.sac_actor = "/nonexistent/vte_no_such_actor.pt";
  auto sac = LoadOodSetSources(HopperManifest(), o);
  ASSERT_FALSE(sac.ok());
  EXPECT_THAT(sac.status().message(), HasSubstr("vte_no_such_actor.pt"));

  OodSetOptions p;
  p.level_policies = "/nonexistent/vte_no_such_policies";
  auto levels = LoadOodSetSources(HopperManifest(), p);
  ASSERT_FALSE(levels.ok());
  EXPECT_THAT(levels.status().message(), HasSubstr("vte_no_such_policies"));

  OodSetOptions q;
  q.level_policies = kLevelPolicies;
  q.mass_scale = -1;
  EXPECT_FALSE(LoadOodSetSources(HopperManifest(), q).ok());
}

TEST(OodSetsTest, TheSacAndPerturbedSetsRollOutTheirPolicies) {
  OodSetOptions o;
  o.episodes = 3;
  o.seed = 10;
  o.sac_actor = kLevelPolicies + "/medium/actor.pt";
  o.level_policies = kLevelPolicies;
  o.mass_scale = 1.5;
  auto sources = LoadOodSetSources(HopperManifest(), o);
  ASSERT_TRUE(sources.ok()) << sources.status();
  auto sets =
      RollOutOodSets("Hopper-v4", std::move(*sources), HopperAttributes());
  ASSERT_TRUE(sets.ok()) << sets.status();
  ASSERT_EQ(sets->size(), 3u);
  EXPECT_EQ((*sets)[0].name, "random_policy");

  const OodSet& sac = (*sets)[1];
  EXPECT_EQ(sac.name, "sac_checkpoint");
  ASSERT_EQ(sac.episodes.num_episodes(), 3);
  double mean = 0;
  for (const EpisodeInfo& e : sac.episodes.episodes) {
    EXPECT_EQ(e.policy, o.sac_actor);
    mean += e.ret / 3;
  }
  EXPECT_EQ(sac.description,
            absl::StrFormat("SAC actor actor.pt (mean return %.0f)", mean));

  // one episode per level (3 / 3), level l from seed + 1000 l
  const OodSet& heavy = (*sets)[2];
  EXPECT_EQ(heavy.name, "perturbed_mass");
  EXPECT_EQ(heavy.description, "the level policies with body mass x 1.5");
  ASSERT_EQ(heavy.episodes.num_episodes(), 3);
  const char* levels[] = {"low", "medium", "expert"};
  for (int l = 0; l < 3; ++l) {
    EXPECT_EQ(heavy.episodes.episodes[l].seed, 10 + 1000 * l);
    EXPECT_EQ(heavy.episodes.episodes[l].policy,
              absl::StrCat(kLevelPolicies, "/", levels[l]));
  }
}

}  // namespace
}  // namespace vte
