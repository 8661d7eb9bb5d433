// Exact Wasserstein distances: permutations, shifts, a case greedy matching
// gets wrong, the pairwise matrix, and input checks.
#include "vte/math/wasserstein.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "absl/status/status.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using PointSet = std::vector<std::vector<double>>;

PointSet RandomSet(int n, int dim, double spread, Rng& rng) {
  PointSet s(n, std::vector<double>(dim));
  for (auto& p : s) {
    for (double& v : p) v = spread * rng.Normal();
  }
  return s;
}

TEST(WassersteinTest, ZeroBetweenASetAndAPermutationOfIt) {
  Rng rng(1);
  const PointSet a = RandomSet(25, 3, 1.0, rng);
  PointSet b = a;
  for (size_t i = b.size() - 1; i > 0; --i) {
    std::swap(b[i], b[rng.UniformInt(i + 1)]);
  }
  ASSERT_NE(a, b);
  for (int p : {1, 2, 3}) {
    absl::StatusOr<double> w = WassersteinDistance(a, b, p);
    ASSERT_TRUE(w.ok()) << w.status();
    EXPECT_EQ(*w, 0.0) << "p = " << p;
  }
}

TEST(WassersteinTest, AShiftCostsItsLength) {
  // W_1 >= |mean(a) - mean(b)| = |v| and W_2^2 = |v|^2 + W_2^2 of the
  // centred sets: both equal |v|, with many competing matchings when the
  // spread is large against |v|
  Rng rng(2);
  const std::vector<double> v = {3.0 / 13, -4.0 / 13, 12.0 / 13};  // unit
  for (double spread : {0.2, 5.0}) {
    for (double length : {1.0, 13.0}) {
      const PointSet a = RandomSet(40, 3, spread, rng);
      PointSet b = a;
      for (auto& x : b) {
        for (int k = 0; k < 3; ++k) x[k] += length * v[k];
      }
      for (int p : {1, 2}) {
        absl::StatusOr<double> w = WassersteinDistance(a, b, p);
        ASSERT_TRUE(w.ok()) << w.status();
        EXPECT_NEAR(*w, length, 1e-9 * length)
            << "p = " << p << ", spread " << spread;
      }
    }
  }
}

TEST(WassersteinTest, BeatsTheGreedyMatching) {
  // 1-D a = {0, 2}, b = {2.1, 4}: greedy pairs the closest points 2 and 2.1
  // first and must then move 0 to 4 (mean squared cost 8.005); crossing
  // them is optimal (4.41 + 4) / 2 = 4.205
  const PointSet a = {{0.0}, {2.0}}, b = {{2.1}, {4.0}};
  absl::StatusOr<double> w2 = WassersteinDistance(a, b, 2);
  ASSERT_TRUE(w2.ok()) << w2.status();
  EXPECT_NEAR(*w2, std::sqrt(4.205), 1e-12);
  absl::StatusOr<double> w1 = WassersteinDistance(a, b, 1);
  ASSERT_TRUE(w1.ok()) << w1.status();
  EXPECT_NEAR(*w1, 2.05, 1e-12);
  // the same in 2-D, with Euclidean costs
  const PointSet a2 = {{0.0, 0.0}, {2.0, 0.0}}, b2 = {{2.0, 0.1}, {4.0, 0.0}};
  absl::StatusOr<double> w = WassersteinDistance(a2, b2, 2);
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_NEAR(*w, std::sqrt((4.0 + 0.01 + 4.0) / 2.0), 1e-12);
}

TEST(WassersteinTest, MatrixIsASymmetricMetric) {
  Rng rng(3);
  std::vector<PointSet> sets;
  for (int s = 0; s < 4; ++s) {
    PointSet x = RandomSet(12, 2, 1.0 + s, rng);
    for (auto& p : x) p[0] += 2.0 * s;
    sets.push_back(x);
  }
  for (int p : {1, 2}) {
    absl::StatusOr<std::vector<std::vector<double>>> m =
        WassersteinMatrix(sets, p);
    ASSERT_TRUE(m.ok()) << m.status();
    ASSERT_EQ(m->size(), 4u);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ((*m)[i].size(), 4u);
      EXPECT_EQ((*m)[i][i], 0.0);
      for (int j = 0; j < 4; ++j) {
        EXPECT_EQ((*m)[i][j], (*m)[j][i]);
        if (i != j) {
          EXPECT_GT((*m)[i][j], 0.0);
          EXPECT_NEAR((*m)[i][j], *WassersteinDistance(sets[i], sets[j], p),
                      1e-12);
        }
        for (int k = 0; k < 4; ++k) {
          EXPECT_LE((*m)[i][k], (*m)[i][j] + (*m)[j][k] + 1e-12);
        }
      }
    }
  }
  absl::StatusOr<std::vector<std::vector<double>>> none = WassersteinMatrix({});
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST(WassersteinTest, RejectsBadInput) {
  auto expect_invalid = [](const absl::Status& s, const char* what) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(what));
  };
  const PointSet two = {{0, 0}, {1, 1}};
  expect_invalid(WassersteinDistance(two, {{0, 0}}).status(),
                 "a has 2 points but b has 1");
  expect_invalid(WassersteinDistance(two, {{0, 0, 0}, {1, 1, 1}}).status(),
                 "a has dimension 2 but b has 3");
  expect_invalid(WassersteinDistance(two, {{0, 0}, {1}}).status(),
                 "b is ragged");
  expect_invalid(WassersteinDistance({}, {}).status(), "a is empty");
  expect_invalid(WassersteinDistance(two, {}).status(), "b is empty");
  expect_invalid(
      WassersteinDistance(
          {{0, std::numeric_limits<double>::infinity()}, {1, 1}}, two)
          .status(),
      "a[0][1] is not finite");
  expect_invalid(WassersteinDistance(two, two, 0).status(), "p must be >= 1");
  expect_invalid(WassersteinMatrix({two, two, {{0, 0}}}).status(),
                 "sets[2] has 1");
  expect_invalid(WassersteinMatrix({two, {{0, 0}, {1}}}).status(),
                 "sets[1] is ragged");
  expect_invalid(WassersteinMatrix({two}, 0).status(), "p must be >= 1");
}

}  // namespace
}  // namespace vte
