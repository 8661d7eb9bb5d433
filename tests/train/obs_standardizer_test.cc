#include "vte/train/obs_standardizer.h"

#include <gtest/gtest.h>

#include <vector>

namespace vte {
namespace {

vte::v1::Standardization Stats(std::vector<float> mean,
                               std::vector<float> std) {
  vte::v1::Standardization s;
  for (float m : mean) s.add_mean(m);
  for (float v : std) s.add_std(v);
  return s;
}

TEST(ObsStandardizerTest, NullStatisticsIsTheIdentity) {
  auto s = ObsStandardizer::Create(nullptr, 3);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->identity());
  const std::vector<double> x = {1.5, -2.0, 7.25};
  std::vector<float> out(3);
  s->Apply(absl::MakeConstSpan(x), out.data());
  EXPECT_EQ(out, (std::vector<float>{1.5f, -2.0f, 7.25f}));
  const torch::Tensor t = torch::tensor({1.0f, 2.0f, 3.0f});
  EXPECT_TRUE(torch::equal(s->Apply(t), t));
}

TEST(ObsStandardizerTest, SpanAndTensorPathsAgreeBitForBit) {
  const auto stats = Stats({1.0f, -2.0f}, {0.5f, 3.0f});
  auto s = ObsStandardizer::Create(&stats, 2);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->identity());
  const std::vector<float> x = {2.0f, 4.0f};
  std::vector<float> out(2);
  s->Apply(absl::MakeConstSpan(x), out.data());
  EXPECT_FLOAT_EQ(out[0], 2.0f);  // (2 - 1) / 0.5
  EXPECT_FLOAT_EQ(out[1], 2.0f);  // (4 + 2) / 3
  // a batch of two rows through the tensor path
  const torch::Tensor batch =
      torch::tensor({2.0f, 4.0f, 1.0f, -2.0f}).view({2, 2});
  const torch::Tensor y = s->Apply(batch);
  ASSERT_EQ(y.sizes(), batch.sizes());
  EXPECT_EQ(y[0][0].item<float>(), out[0]);
  EXPECT_EQ(y[0][1].item<float>(), out[1]);
  EXPECT_EQ(y[1][0].item<float>(), 0.0f);
  EXPECT_EQ(y[1][1].item<float>(), 0.0f);
}

TEST(ObsStandardizerTest, RejectsStatisticsThatDoNotFit) {
  const auto short_stats = Stats({0.0f}, {1.0f});
  auto s = ObsStandardizer::Create(&short_stats, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("2 means"), std::string::npos)
      << s.status();
  const auto zero_std = Stats({0.0f, 0.0f}, {1.0f, 0.0f});
  s = ObsStandardizer::Create(&zero_std, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("std[1]"), std::string::npos)
      << s.status();
  EXPECT_FALSE(ObsStandardizer::Create(nullptr, 0).ok());
}

}  // namespace
}  // namespace vte
