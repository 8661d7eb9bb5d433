// PCA: known axes of stretched clouds, variance bookkeeping, the sign
// convention, the Jacobi eigen-solver itself, and input checks.
#include "vte/math/pca.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "absl/status/status.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using Matrix = std::vector<std::vector<double>>;

double Dot(const std::vector<double>& a, const std::vector<double>& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

// n points mean + sum_k std[k] g_k axes[k], g_k standard normal.
Matrix StretchedCloud(int n, const std::vector<double>& mean,
                      const Matrix& axes, const std::vector<double>& std_dev,
                      uint64_t seed) {
  Rng rng(seed);
  Matrix points(n, mean);
  for (auto& p : points) {
    for (size_t k = 0; k < axes.size(); ++k) {
      const double g = std_dev[k] * rng.Normal();
      for (size_t j = 0; j < p.size(); ++j) p[j] += g * axes[k][j];
    }
  }
  return points;
}

// Sample variance (N - 1) of column c.
double ColumnVariance(const Matrix& m, int c, double* mean_out) {
  double mean = 0.0;
  for (const auto& row : m) mean += row[c];
  mean /= static_cast<double>(m.size());
  double var = 0.0;
  for (const auto& row : m) var += (row[c] - mean) * (row[c] - mean);
  if (mean_out != nullptr) *mean_out = mean;
  return var / static_cast<double>(m.size() - 1);
}

TEST(PcaTest, RecoversTheAxesOfAStretched3dCloud) {
  // an orthonormal frame, standard deviations 5, 1 and 0.2 along it
  const Matrix axes = {{1.0 / 3, 2.0 / 3, 2.0 / 3},
                       {2.0 / 3, 1.0 / 3, -2.0 / 3},
                       {2.0 / 3, -2.0 / 3, 1.0 / 3}};
  const Matrix points =
      StretchedCloud(4000, {10, -3, 4}, axes, {5.0, 1.0, 0.2}, 17);
  absl::StatusOr<PcaResult> r = Pca(points, 3);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->components.size(), 3u);
  ASSERT_EQ(r->explained_variance_ratio.size(), 3u);
  ASSERT_EQ(r->projected.size(), points.size());
  EXPECT_NEAR(r->mean[0], 10, 0.3);
  EXPECT_NEAR(r->mean[1], -3, 0.3);
  EXPECT_NEAR(r->mean[2], 4, 0.3);

  // the first axis has a positive largest entry: recovered with its sign
  EXPECT_GT(Dot(r->components[0], axes[0]), 0.999);
  EXPECT_GT(std::abs(Dot(r->components[1], axes[1])), 0.99);
  EXPECT_GT(std::abs(Dot(r->components[2], axes[2])), 0.99);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      EXPECT_NEAR(Dot(r->components[a], r->components[b]), a == b ? 1 : 0,
                  1e-12);
    }
  }

  // ratios decrease and (with every component kept) sum to 1
  const std::vector<double>& ratio = r->explained_variance_ratio;
  EXPECT_GT(ratio[0], ratio[1]);
  EXPECT_GT(ratio[1], ratio[2]);
  EXPECT_NEAR(ratio[0] + ratio[1] + ratio[2], 1.0, 1e-12);
  EXPECT_NEAR(ratio[0], 25.0 / 26.04, 0.01);

  // the projections carry exactly the explained share of the total
  // variance, about 25, 1 and 0.04, centred and uncorrelated
  double total = 0.0;
  for (int j = 0; j < 3; ++j) {
    total += ColumnVariance(points, j, nullptr);
  }
  for (int c = 0; c < 3; ++c) {
    double mean;
    const double var = ColumnVariance(r->projected, c, &mean);
    EXPECT_NEAR(mean, 0.0, 1e-9);
    EXPECT_NEAR(var, ratio[c] * total, 1e-9 * total);
  }
  EXPECT_NEAR(ColumnVariance(r->projected, 0, nullptr), 25.0, 2.5);
  EXPECT_NEAR(ColumnVariance(r->projected, 1, nullptr), 1.0, 0.1);
  double cross = 0.0;
  for (const auto& row : r->projected) cross += row[0] * row[1];
  EXPECT_NEAR(cross / static_cast<double>(points.size()), 0.0, 1e-9);
}

TEST(PcaTest, KeepsTheTopComponentsAndFixesTheirSign) {
  // a 2-D cloud along (-0.6, 0.8): its largest entry is positive, so the
  // component is that vector and not its negation, whichever way the data
  // were generated
  for (double sign : {1.0, -1.0}) {
    const Matrix points = StretchedCloud(
        2000, {1, 2}, {{-0.6 * sign, 0.8 * sign}, {0.8, 0.6}}, {3.0, 0.5}, 4);
    absl::StatusOr<PcaResult> r = Pca(points, 1);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ(r->components.size(), 1u);
    EXPECT_NEAR(r->components[0][0], -0.6, 0.01);
    EXPECT_NEAR(r->components[0][1], 0.8, 0.01);
    ASSERT_EQ(r->explained_variance_ratio.size(), 1u);
    EXPECT_LT(r->explained_variance_ratio[0], 1.0);
    EXPECT_NEAR(r->explained_variance_ratio[0], 9.0 / 9.25, 0.01);
    ASSERT_EQ(r->projected[0].size(), 1u);
  }
}

TEST(PcaTest, CoincidentPointsHaveZeroRatios) {
  absl::StatusOr<PcaResult> r = Pca({{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}, 2);
  ASSERT_TRUE(r.ok()) << r.status();
  for (double ratio : r->explained_variance_ratio) EXPECT_EQ(ratio, 0.0);
  for (const auto& row : r->projected) {
    for (double v : row) EXPECT_EQ(v, 0.0);
  }
}

TEST(PcaTest, SymmetricEigenDecomposesRandomMatrices) {
  Rng rng(23);
  for (int n : {1, 2, 5, 16, 40}) {
    Matrix a(n, std::vector<double>(n));
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) a[i][j] = a[j][i] = rng.Normal();
    }
    const internal::SymmetricEigenResult e = internal::SymmetricEigen(a);
    ASSERT_EQ(e.values.size(), static_cast<size_t>(n));
    ASSERT_EQ(e.vectors.size(), static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      if (k > 0) {
        EXPECT_GE(e.values[k - 1], e.values[k]);
      }
      for (int i = 0; i < n; ++i) {  // (A v)_i = lambda v_i
        EXPECT_NEAR(Dot(a[i], e.vectors[k]), e.values[k] * e.vectors[k][i],
                    1e-10)
            << "n " << n << " eigenpair " << k;
      }
      for (int l = 0; l < n; ++l) {
        EXPECT_NEAR(Dot(e.vectors[k], e.vectors[l]), k == l ? 1 : 0, 1e-12);
      }
    }
  }
  // a repeated eigenvalue
  const internal::SymmetricEigenResult e =
      internal::SymmetricEigen({{2, 0, 0}, {0, 2, 0}, {0, 0, 5}});
  EXPECT_EQ(e.values, (std::vector<double>{5, 2, 2}));
}

TEST(PcaTest, RejectsBadInput) {
  auto expect_invalid = [](const absl::Status& s, const char* what) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(what));
  };
  expect_invalid(Pca({}, 1).status(), "empty");
  expect_invalid(Pca({{1, 2}}, 1).status(), "at least 2");
  expect_invalid(Pca({{1, 2}, {3}}, 1).status(), "ragged");
  expect_invalid(
      Pca({{1, 2}, {3, std::numeric_limits<double>::quiet_NaN()}}, 1).status(),
      "[1][1] is not finite");
  expect_invalid(Pca({{1, 2}, {3, 4}}, 0).status(), "k = 0");
  expect_invalid(Pca({{1, 2}, {3, 4}}, 3).status(), "dim = 2");
}

}  // namespace
}  // namespace vte
