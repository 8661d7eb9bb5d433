#include "vte/models/training_statistics.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace vte {
namespace {

TEST(TrainingStatisticsTest, UsesOnlyTheListedRowsWithPopulationStd) {
  // rows 0 and 2 are training rows; row 1 would shift both statistics
  const torch::Tensor x = torch::tensor({1.0f, 10.0f,     //
                                         100.0f, -50.0f,  //
                                         3.0f, 14.0f})
                              .reshape({3, 2});
  const ColumnStatistics s = TrainingColumnStatistics(x, {0, 2});
  EXPECT_FLOAT_EQ(s.mean[0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(s.mean[1].item<float>(), 12.0f);
  EXPECT_FLOAT_EQ(s.std[0].item<float>(), 1.0f);  // not sqrt(2): population
  EXPECT_FLOAT_EQ(s.std[1].item<float>(), 2.0f);
}

TEST(TrainingStatisticsTest, AConstantColumnGetsTheFloorNotZero) {
  const torch::Tensor x =
      torch::tensor({5.0f, 1.0f, 5.0f, 2.0f}).reshape({2, 2});
  const ColumnStatistics s = TrainingColumnStatistics(x, {0, 1});
  EXPECT_FLOAT_EQ(s.std[0].item<float>(), 1e-6f);
  EXPECT_TRUE(torch::isfinite((x - s.mean) / s.std).all().item<bool>());
}

TEST(TrainingStatisticsTest, StandardizationCarriesEveryColumnInOrder) {
  const ColumnStatistics s{torch::tensor({1.0, 2.0, 3.0}),
                           torch::tensor({0.5, 0.25, 4.0})};
  const vte::v1::Standardization st = ToStandardization(s);
  ASSERT_EQ(st.mean_size(), 3);
  ASSERT_EQ(st.std_size(), 3);
  EXPECT_FLOAT_EQ(st.mean(2), 3.0f);
  EXPECT_FLOAT_EQ(st.std(1), 0.25f);
}

}  // namespace
}  // namespace vte
