// The perturbation study on real Hopper episodes with a hand-made policy
// that reads only conditioning dimension 0 (a constant torque of that
// value): shifting dimension 0 changes the behaviour, shifting dimension 1
// reproduces the unshifted episodes exactly (same reset seeds), and the
// per-episode speed and pitch statistics are the ones RunEpisodes measures.
#include "vte/eval/perturbation_study.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "vte/rollout/policy_evaluation.h"

namespace vte {
namespace {

// Every joint gets torque cond[0] (clamped to the action range).
torch::Tensor TorqueFromDim0(const torch::Tensor& obs,
                             const torch::Tensor& cond) {
  return cond.index({torch::indexing::Slice(), torch::indexing::Slice(0, 1)})
      .clamp(-1, 1)
      .expand({obs.size(0), 3})
      .contiguous();
}

TEST(PerturbationStudyTest, OnlyTheDimensionThePolicyReadsMovesTheBehaviour) {
  PerturbationOptions options;
  options.shifts = {-2.0, 2.0};
  options.episodes = 2;
  options.base_seed = 7;
  const std::vector<std::vector<float>> base = {{0.0f, 0.0f}, {0.3f, 0.0f}};
  const std::vector<float> scale = {0.2f, 0.5f};
  auto r =
      RunPerturbationStudy("Hopper-v4", base, scale, options, TorqueFromDim0);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->levels, 2);
  EXPECT_EQ(r->dims, 2);
  // per level: the base cell and 2 dims x 2 shifts
  EXPECT_EQ(r->cells.size(), 2u * (1 + 2 * 2));
  for (int l = 0; l < 2; ++l) {
    const PerturbationCell* b = r->Find(l, -1, 0);
    ASSERT_NE(b, nullptr);
    for (double s : options.shifts) {
      const PerturbationCell* ignored = r->Find(l, 1, s);
      ASSERT_NE(ignored, nullptr);
      EXPECT_EQ(ignored->return_mean, b->return_mean);
      EXPECT_EQ(ignored->speed_mean, b->speed_mean);
      EXPECT_EQ(ignored->pitch_mean, b->pitch_mean);
      const PerturbationCell* read = r->Find(l, 0, s);
      ASSERT_NE(read, nullptr);
      EXPECT_NE(read->return_mean, b->return_mean)
          << "level " << l << " shift " << s;
      EXPECT_NE(read->pitch_mean, b->pitch_mean);
    }
  }
  // the two levels' bases differ in dimension 0, so their episodes do too
  EXPECT_NE(r->Find(0, -1, 0)->return_mean, r->Find(1, -1, 0)->return_mean);
}

TEST(PerturbationStudyTest, CellsMatchTheEpisodesTheyAreMadeOf) {
  PerturbationOptions options;
  options.shifts = {1.0};
  options.episodes = 3;
  options.base_seed = 11;
  auto r = RunPerturbationStudy("Hopper-v4", {{0.4f}}, {0.5f}, options,
                                TorqueFromDim0);
  ASSERT_TRUE(r.ok()) << r.status();
  // the shifted cell: torque 0.4 + 1 * 0.5 = 0.9 on every joint
  auto stats = RunEpisodes("Hopper-v4", 3, 11, [](const torch::Tensor& obs) {
    return torch::full({obs.size(0), 3}, 0.9f);
  });
  ASSERT_TRUE(stats.ok()) << stats.status();
  const PerturbationCell* c = r->Find(0, 0, 1.0);
  ASSERT_NE(c, nullptr);
  EXPECT_DOUBLE_EQ(c->return_mean, stats->mean_return());
  EXPECT_DOUBLE_EQ(c->length_mean, stats->mean_length());
  double speed = 0, pitch = 0;
  for (int i = 0; i < 3; ++i) {
    speed += stats->mean_x_velocity[i] / 3;
    pitch += stats->mean_torso_pitch[i] / 3;
    EXPECT_TRUE(std::isfinite(stats->mean_x_velocity[i]));
    // a constant full torque tips the hopper: its pitch leaves upright
    EXPECT_GT(std::abs(stats->mean_torso_pitch[i]), 1e-3);
  }
  EXPECT_NEAR(c->speed_mean, speed, 1e-12);
  EXPECT_NEAR(c->pitch_mean, pitch, 1e-12);
}

TEST(PerturbationStudyTest, RefusesMismatchedWidthsAndBadScales) {
  PerturbationOptions options;
  EXPECT_EQ(RunPerturbationStudy("Hopper-v4", {{0.0f, 0.0f}}, {1.0f}, options,
                                 TorqueFromDim0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(RunPerturbationStudy("Hopper-v4", {{0.0f}}, {0.0f}, options,
                                 TorqueFromDim0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  options.episodes = 0;
  EXPECT_EQ(RunPerturbationStudy("Hopper-v4", {{0.0f}}, {1.0f}, options,
                                 TorqueFromDim0)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(PerturbationStudyTest, MarkdownHasARowPerDimensionAndLevel) {
  PerturbationOptions options;
  options.episodes = 1;
  auto r = RunPerturbationStudy("Hopper-v4", {{0.0f, 0.1f}, {0.2f, 0.1f}},
                                {0.1f, 0.1f}, options, TorqueFromDim0);
  ASSERT_TRUE(r.ok()) << r.status();
  const std::string md = PerturbationMarkdown(*r, {"low", "expert"}, "T");
  EXPECT_NE(md.find("### T"), std::string::npos);
  EXPECT_NE(md.find("*low*"), std::string::npos);
  EXPECT_NE(md.find("*expert*"), std::string::npos);
  EXPECT_NE(md.find("return -2 sd"), std::string::npos);
  EXPECT_NE(md.find("| 1 |"), std::string::npos);
}

TEST(PerturbationStudyTest, BaseConditioningIsTheMeanDemonstrationEmbedding) {
  TrajectoryDataset ds;
  ds.attrs.level_names = {"low", "medium", "expert"};
  // episodes: 0 low train, 1 low demo, 2 unknown-level demo, 3 low demo,
  // 4 expert demo; medium has no demonstration
  const int levels[] = {0, 0, -1, 0, 2};
  const int splits[] = {0, 1, 1, 1, 1};
  DatasetEmbeddings raw;
  raw.dim = 2;
  for (int e = 0; e < 5; ++e) {
    EpisodeInfo info;
    info.level = levels[e];
    info.split = static_cast<uint8_t>(splits[e]);
    ds.episodes.push_back(info);
    raw.episodes.push_back(e);
    raw.mu.insert(raw.mu.end(), {static_cast<float>(e), 10.0f * e});
  }
  const std::vector<std::vector<float>> base =
      DemonstrationMeanEmbeddings(ds, raw);
  ASSERT_EQ(base.size(), 3u);
  EXPECT_EQ(base[0], (std::vector<float>{2.0f, 20.0f}));  // episodes 1 and 3
  EXPECT_TRUE(base[1].empty());
  EXPECT_EQ(base[2], (std::vector<float>{4.0f, 40.0f}));
}

}  // namespace
}  // namespace vte
