#include "vte/serving/ood_score.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vte {
namespace {

TEST(OodScoreTest, PriorKlMatchesTheClosedForm) {
  // one row: mu = (1, 0), logvar = (0, log 2)
  const float mu[] = {1, 0}, lv[] = {0, static_cast<float>(std::log(2.0))};
  const auto kl = PriorKl(mu, lv, 2);
  ASSERT_EQ(kl.size(), 1u);
  EXPECT_NEAR(kl[0], 0.5 * (1 + 1 - 1 - 0) + 0.5 * (2 - 1 - std::log(2.0)),
              1e-6);
}

TEST(OodScoreTest, MahalanobisOfAFittedGaussian) {
  // x ~ N(0, diag(1, 25)): a point at (0, 5) is 1 sigma away, as is (1, 0)
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0, 1);
  std::vector<float> pts;
  for (int i = 0; i < 20000; ++i) {
    pts.push_back(n(rng));
    pts.push_back(5 * n(rng));
  }
  auto fit = FitGaussian(pts, 2, 0.0);
  ASSERT_TRUE(fit.ok()) << fit.status();
  const float q[] = {0, 5, 1, 0, 3, 0};
  const auto d = MahalanobisDistances(q, 2, *fit);
  EXPECT_NEAR(d[0], 1.0, 0.03);
  EXPECT_NEAR(d[1], 1.0, 0.03);
  EXPECT_NEAR(d[2], 3.0, 0.08);
  EXPECT_EQ(FitGaussian({1.0f, 2.0f}, 2).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(OodScoreTest, AurocCountsPairsAndTies) {
  EXPECT_DOUBLE_EQ(Auroc({1, 2, 3}, {4, 5}), 1.0);
  EXPECT_DOUBLE_EQ(Auroc({4, 5}, {1, 2, 3}), 0.0);
  EXPECT_DOUBLE_EQ(Auroc({1, 2}, {2}), 0.75);  // one win, one tie
  EXPECT_TRUE(std::isnan(Auroc({}, {1})));
}

TEST(OodScoreTest, CalibrationThresholdsAndQuantiles) {
  std::vector<float> held_out;
  for (int i = 100; i >= 1; --i) held_out.push_back(static_cast<float>(i));
  vte::v1::OodCalibration c;
  c.set_score(vte::v1::OodCalibration::PRIOR_KL);
  ASSERT_TRUE(SetCalibration(held_out, "validation", &c).ok());
  EXPECT_TRUE(std::is_sorted(c.calibration_scores().begin(),
                             c.calibration_scores().end()));
  EXPECT_NEAR(c.threshold_p95(), 95.05, 1e-3);
  EXPECT_NEAR(c.threshold_p99(), 99.01, 1e-3);
  EXPECT_TRUE(ValidateOodCalibration(c, 4).ok());
  const vte::v1::OodScore typical = DescribeOodScore(50.5f, c);
  EXPECT_NEAR(typical.calibration_quantile(), 0.5, 1e-6);
  EXPECT_FALSE(typical.beyond_p95());
  const vte::v1::OodScore far = DescribeOodScore(1000.0f, c);
  EXPECT_FLOAT_EQ(far.calibration_quantile(), 1.0f);
  EXPECT_TRUE(far.beyond_p95() && far.beyond_p99());
  EXPECT_EQ(SetCalibration({}, "x", &c).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SetCalibration({1.0f, std::nanf("")}, "x", &c).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(OodScoreTest, ValidationNamesTheField) {
  vte::v1::OodCalibration c;
  EXPECT_NE(ValidateOodCalibration(c, 2).message().find("ood.score"),
            std::string::npos);
  c.set_score(vte::v1::OodCalibration::MAHALANOBIS);
  c.add_calibration_scores(1);
  c.add_mean(0);
  const absl::Status s = ValidateOodCalibration(c, 2);
  EXPECT_NE(s.message().find("ood.mean / precision"), std::string::npos) << s;
}

}  // namespace
}  // namespace vte
