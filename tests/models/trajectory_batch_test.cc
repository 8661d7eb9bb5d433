// Packing variable-length trajectories: striding, cutting, standardising,
// masks, and the masked mean.
#include "vte/models/trajectory_batch.h"

#include <gtest/gtest.h>

#include <vector>

namespace vte {
namespace {

vte::v1::SequencePreprocessing Pre(int stride, int max_steps,
                                   bool standardize = false) {
  vte::v1::SequencePreprocessing p;
  p.set_time_stride(stride);
  p.set_max_steps(max_steps);
  p.set_standardize_observations(standardize);
  return p;
}

// obs[t] = {t, 10 t}, act[t] = {-t}, for `steps` steps.
struct Traj {
  explicit Traj(int steps) : steps(steps) {
    for (int t = 0; t < steps; ++t) {
      obs.push_back(t);
      obs.push_back(10.0f * t);
      act.push_back(-t);
    }
  }
  TrajectoryView view() const { return {obs, act, steps}; }
  int steps;
  std::vector<float> obs, act;
};

TEST(PreprocessedLengthTest, StridesFromStepZeroAndCuts) {
  EXPECT_EQ(PreprocessedLength(10, Pre(1, 0)), 10);
  EXPECT_EQ(PreprocessedLength(10, Pre(3, 0)), 4);  // steps 0, 3, 6, 9
  EXPECT_EQ(PreprocessedLength(9, Pre(3, 0)), 3);   // steps 0, 3, 6
  EXPECT_EQ(PreprocessedLength(1, Pre(4, 0)), 1);
  EXPECT_EQ(PreprocessedLength(1000, Pre(4, 200)), 200);
  EXPECT_EQ(PreprocessedLength(0, Pre(2, 5)), 0);
  EXPECT_EQ(PreprocessedLength(5, Pre(0, 0)), 5);  // stride 0 means 1
}

TEST(PackTrajectoriesTest, PadsMasksAndStrides) {
  const Traj a(7), b(3);
  const std::vector<TrajectoryView> views = {a.view(), b.view()};
  const TrajectoryBatch batch = PackTrajectories(views, 2, 1, Pre(2, 0));
  ASSERT_EQ(batch.batch(), 2);
  ASSERT_EQ(batch.steps(), 4);  // a keeps 0, 2, 4, 6
  EXPECT_EQ(batch.lengths[0].item<int64_t>(), 4);
  EXPECT_EQ(batch.lengths[1].item<int64_t>(), 2);  // b keeps 0, 2
  EXPECT_EQ(batch.mask.sum().item<int64_t>(), 6);
  EXPECT_TRUE(batch.mask[1][1].item<bool>());
  EXPECT_FALSE(batch.mask[1][2].item<bool>());
  EXPECT_FLOAT_EQ(batch.obs[0][3][0].item<float>(), 6.0f);
  EXPECT_FLOAT_EQ(batch.obs[0][3][1].item<float>(), 60.0f);
  EXPECT_FLOAT_EQ(batch.act[0][2][0].item<float>(), -4.0f);
  EXPECT_FLOAT_EQ(batch.act[1][1][0].item<float>(), -2.0f);
  // padding is zero
  EXPECT_EQ(batch.obs[1].narrow(0, 2, 2).abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(batch.act[1].narrow(0, 2, 2).abs().sum().item<float>(), 0.0f);
}

TEST(PackTrajectoriesTest, CutsAtMaxStepsAndStandardisesValidStepsOnly) {
  const Traj a(10), b(2);
  const std::vector<TrajectoryView> views = {a.view(), b.view()};
  vte::v1::Standardization stats;
  stats.add_mean(1.0f);
  stats.add_mean(10.0f);
  stats.add_std(2.0f);
  stats.add_std(5.0f);
  const TrajectoryBatch batch =
      PackTrajectories(views, 2, 1, Pre(1, 5, true), &stats);
  ASSERT_EQ(batch.steps(), 5);
  EXPECT_EQ(batch.lengths[0].item<int64_t>(), 5);
  EXPECT_FLOAT_EQ(batch.obs[0][4][0].item<float>(), (4.0f - 1.0f) / 2.0f);
  EXPECT_FLOAT_EQ(batch.obs[0][4][1].item<float>(), (40.0f - 10.0f) / 5.0f);
  EXPECT_FLOAT_EQ(batch.act[0][4][0].item<float>(),
                  -4.0f);  // actions are not scaled
  EXPECT_EQ(batch.obs[1].narrow(0, 2, 3).abs().sum().item<float>(), 0.0f);

  // without the flag the statistics are ignored
  const TrajectoryBatch raw =
      PackTrajectories(views, 2, 1, Pre(1, 5, false), &stats);
  EXPECT_FLOAT_EQ(raw.obs[0][4][0].item<float>(), 4.0f);
}

TEST(PackTrajectoriesTest, EmptyBatch) {
  const TrajectoryBatch batch = PackTrajectories({}, 3, 2, Pre(1, 0));
  EXPECT_EQ(batch.batch(), 0);
  EXPECT_EQ(batch.steps(), 0);
  EXPECT_EQ(batch.obs.size(2), 3);
}

TEST(MaskedMeanTest, IgnoresPadding) {
  auto x = torch::tensor({1.0f, 2.0f, 3.0f, 100.0f, 4.0f, 6.0f, -50.0f, -50.0f})
               .view({2, 4, 1});
  auto mask = torch::tensor({true, true, true, false, true, true, false, false})
                  .view({2, 4});
  auto m = MaskedMean(x, mask);
  ASSERT_EQ(m.sizes(), (std::vector<int64_t>{2, 1}));
  EXPECT_FLOAT_EQ(m[0][0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(m[1][0].item<float>(), 5.0f);
  // a row without valid steps pools to zero, not NaN
  auto none = MaskedMean(x, torch::zeros({2, 4}, torch::kBool));
  EXPECT_EQ(none.abs().sum().item<float>(), 0.0f);
}

}  // namespace
}  // namespace vte
