// K-Means, the Hungarian solver and the clustering error.
#include "vte/math/clustering.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <vector>

#include "vte/util/random.h"

namespace vte {
namespace {

using Matrix = std::vector<std::vector<double>>;

double AssignmentCost(const Matrix& cost, const std::vector<int>& col_of_row) {
  double total = 0.0;
  for (size_t i = 0; i < col_of_row.size(); ++i) {
    if (col_of_row[i] >= 0) total += cost[i][col_of_row[i]];
  }
  return total;
}

// The cheapest assignment of min(n, m) pairs by enumeration.
double BruteForceCost(const Matrix& cost) {
  const int n = static_cast<int>(cost.size()),
            m = static_cast<int>(cost[0].size());
  const bool rows_pick = n <= m;
  const int small = std::min(n, m), large = std::max(n, m);
  std::vector<int> perm(large);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double c = 0.0;
    for (int i = 0; i < small; ++i)
      c += rows_pick ? cost[i][perm[i]] : cost[perm[i]][i];
    best = std::min(best, c);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

Matrix RandomMatrix(int n, int m, Rng& rng) {
  Matrix c(n, std::vector<double>(m));
  for (auto& row : c) {
    for (double& v : row)
      v = std::floor(rng.Uniform(0, 20));  // ties are likely
  }
  return c;
}

void ExpectValidAssignment(const std::vector<int>& col_of_row, int n, int m) {
  ASSERT_EQ(static_cast<int>(col_of_row.size()), n);
  std::vector<int> used(m, 0);
  int assigned = 0;
  for (int c : col_of_row) {
    if (c < 0) continue;
    ASSERT_LT(c, m);
    EXPECT_EQ(++used[c], 1) << "column " << c << " used twice";
    ++assigned;
  }
  EXPECT_EQ(assigned, std::min(n, m));
}

TEST(SolveAssignmentTest, MatchesBruteForceOnRandomSquareMatrices) {
  Rng rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    const Matrix cost = RandomMatrix(6, 6, rng);
    const std::vector<int> a = SolveAssignment(cost);
    ExpectValidAssignment(a, 6, 6);
    EXPECT_DOUBLE_EQ(AssignmentCost(cost, a), BruteForceCost(cost))
        << "trial " << trial;
  }
}

TEST(SolveAssignmentTest, MatchesBruteForceOnRectangularMatrices) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    for (auto [n, m] :
         {std::pair{4, 6}, std::pair{6, 4}, std::pair{1, 5}, std::pair{5, 1}}) {
      const Matrix cost = RandomMatrix(n, m, rng);
      const std::vector<int> a = SolveAssignment(cost);
      ExpectValidAssignment(a, n, m);
      EXPECT_DOUBLE_EQ(AssignmentCost(cost, a), BruteForceCost(cost))
          << n << "x" << m;
    }
  }
}

TEST(SolveAssignmentTest, HandlesNegativeCostsAndEdgeCases) {
  // maximising a score = minimising its negation
  const Matrix score = {{-1, -9, -2}, {-8, -1, -1}, {-1, -1, -7}};
  EXPECT_EQ(SolveAssignment(score), (std::vector<int>{1, 0, 2}));
  EXPECT_TRUE(SolveAssignment({}).empty());
  EXPECT_TRUE(SolveAssignment({{1, 2}, {3}}).empty());  // ragged
  EXPECT_EQ(SolveAssignment({{5.0}}), (std::vector<int>{0}));
}

TEST(ClusteringErrorTest, ZeroForAPermutedPerfectClustering) {
  const std::vector<int> labels = {0, 0, 1, 1, 2, 2, 2};
  const std::vector<int> assigned = {2, 2, 0, 0, 1, 1, 1};
  EXPECT_DOUBLE_EQ(ClusteringError(assigned, labels, 3), 0.0);
}

TEST(ClusteringErrorTest, CountsPointsOutsideTheBestMatching) {
  // clusters {0: labels 0,0,1}, {1: labels 1,1,0}: best matching 0->0, 1->1
  const std::vector<int> labels = {0, 0, 1, 1, 1, 0};
  const std::vector<int> assigned = {0, 0, 0, 1, 1, 1};
  EXPECT_NEAR(ClusteringError(assigned, labels, 2), 2.0 / 6.0, 1e-12);
  // everything in one cluster: only the largest level can match it
  EXPECT_NEAR(ClusteringError({0, 0, 0, 0}, {0, 1, 1, 1}, 2), 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(ClusteringError({}, {}, 3), 0.0);
  EXPECT_DOUBLE_EQ(ClusteringError({0}, {0, 1}, 2), 1.0);
}

Matrix Blobs(const Matrix& centres, int per_blob, double spread, Rng& rng,
             std::vector<int>* labels) {
  Matrix points;
  for (int b = 0; b < static_cast<int>(centres.size()); ++b) {
    for (int i = 0; i < per_blob; ++i) {
      std::vector<double> p = centres[b];
      for (double& v : p) v += spread * rng.Normal();
      points.push_back(p);
      labels->push_back(b);
    }
  }
  return points;
}

TEST(KMeansTest, RecoversWellSeparatedBlobs) {
  Rng data_rng(3);
  std::vector<int> labels;
  const Matrix points = Blobs({{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}},
                              25, 0.5, data_rng, &labels);
  Rng rng(1);
  const KMeansResult r = KMeans(points, 4, rng);
  ASSERT_EQ(r.assignment.size(), points.size());
  ASSERT_EQ(r.centroids.size(), 4u);
  EXPECT_DOUBLE_EQ(ClusteringError(r.assignment, labels, 4), 0.0);
  // inertia is about n * dim * spread^2
  EXPECT_LT(r.inertia, 100 * 3 * 0.25 * 1.5);
}

TEST(KMeansTest, IsDeterministicGivenTheSeedAndHandlesSmallInputs) {
  Rng data_rng(5);
  std::vector<int> labels;
  const Matrix points = Blobs({{0, 0}, {3, 3}}, 20, 1.0, data_rng, &labels);
  Rng a(9), b(9);
  EXPECT_EQ(KMeans(points, 2, a).assignment, KMeans(points, 2, b).assignment);

  Rng rng(2);
  const KMeansResult few = KMeans({{1, 1}, {2, 2}}, 5, rng);  // k > n
  EXPECT_EQ(few.centroids.size(), 2u);
  EXPECT_NE(few.assignment[0], few.assignment[1]);
  EXPECT_DOUBLE_EQ(few.inertia, 0.0);
  const KMeansResult same =
      KMeans({{1, 1}, {1, 1}, {1, 1}}, 2, rng);  // duplicates
  EXPECT_EQ(same.assignment.size(), 3u);
  EXPECT_DOUBLE_EQ(same.inertia, 0.0);
  EXPECT_TRUE(KMeans({}, 3, rng).assignment.empty());
}

}  // namespace
}  // namespace vte
