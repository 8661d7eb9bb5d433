// Exact t-SNE: cluster structure survives, determinism, the perplexity
// calibration of the input affinities, and input checks.
#include "vte/math/tsne.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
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

// `per_cluster` points around each of `clusters` centres placed `separation`
// apart along distinct axes, unit Gaussian spread, in `dim` dimensions.
Matrix GaussianClusters(int clusters, int per_cluster, int dim,
                        double separation, uint64_t seed,
                        std::vector<int>* labels) {
  Rng rng(seed);
  Matrix points;
  for (int c = 0; c < clusters; ++c) {
    for (int i = 0; i < per_cluster; ++i) {
      std::vector<double> p(dim);
      for (double& v : p) v = rng.Normal();
      p[c % dim] += separation;
      points.push_back(p);
      if (labels != nullptr) labels->push_back(c);
    }
  }
  return points;
}

double Distance2d(const std::array<double, 2>& a,
                  const std::array<double, 2>& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

TEST(TsneTest, KeepsWellSeparatedClustersApart) {
  std::vector<int> labels;
  const Matrix points = GaussianClusters(3, 40, 10, 12.0, 3, &labels);
  absl::StatusOr<std::vector<std::array<double, 2>>> y = Tsne(points, {});
  ASSERT_TRUE(y.ok()) << y.status();
  const size_t n = points.size();
  ASSERT_EQ(y->size(), n);

  // every point's 5 nearest neighbours in the plane share its cluster
  constexpr int kNeighbours = 5;
  for (size_t i = 0; i < n; ++i) {
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + kNeighbours + 1,
                      order.end(), [&](size_t a, size_t b) {
                        return Distance2d((*y)[i], (*y)[a]) <
                               Distance2d((*y)[i], (*y)[b]);
                      });
    for (int k = 1; k <= kNeighbours; ++k) {
      EXPECT_EQ(labels[order[k]], labels[i])
          << "point " << i << " neighbour " << k;
    }
  }

  // centroids far apart relative to the clusters' own spread
  std::array<double, 2> centroid[3] = {};
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 2; ++c) centroid[labels[i]][c] += (*y)[i][c] / 40.0;
  }
  double max_spread = 0.0;
  for (size_t i = 0; i < n; ++i) {
    max_spread = std::max(max_spread, Distance2d((*y)[i], centroid[labels[i]]));
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      EXPECT_GT(Distance2d(centroid[a], centroid[b]), 2.0 * max_spread)
          << "clusters " << a << " and " << b;
    }
  }
}

TEST(TsneTest, IsDeterministicForASeed) {
  const Matrix points = GaussianClusters(2, 30, 4, 5.0, 8, nullptr);
  TsneOptions options;
  options.perplexity = 10;
  options.iterations = 300;
  const auto a = Tsne(points, options), b = Tsne(points, options);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
  options.seed = 2;
  const auto c = Tsne(points, options);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(*a, *c);
}

double RowPerplexity(const std::vector<double>& row) {
  double entropy = 0.0;
  for (double p : row) {
    if (p > 0.0) entropy -= p * std::log(p);
  }
  return std::exp(entropy);
}

TEST(TsneTest, ConditionalProbabilitiesMatchThePerplexity) {
  // clustered data, and the same scaled up 1000x (the nearest and farthest
  // kernel weights differ by far more than a double's range)
  Matrix points = GaussianClusters(3, 50, 6, 8.0, 5, nullptr);
  Matrix scaled = points;
  for (auto& row : scaled) {
    for (double& v : row) v *= 1000.0;
  }
  for (const Matrix* data : {&points, &scaled}) {
    for (double perplexity : {2.0, 5.0, 30.0, 100.0}) {
      const auto p = internal::ConditionalProbabilities(*data, perplexity);
      ASSERT_TRUE(p.ok()) << p.status();
      ASSERT_EQ(p->size(), data->size());
      for (size_t i = 0; i < p->size(); ++i) {
        const std::vector<double>& row = (*p)[i];
        EXPECT_EQ(row[i], 0.0);
        EXPECT_NEAR(std::accumulate(row.begin(), row.end(), 0.0), 1.0, 1e-12);
        EXPECT_NEAR(RowPerplexity(row), perplexity, 1e-3)
            << "row " << i << ", target " << perplexity;
      }
    }
  }
}

TEST(TsneTest, EquidistantPointsGetUniformRows) {
  // the corners of a regular simplex: every row has one distance only
  const Matrix points = {
      {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  const auto p = internal::ConditionalProbabilities(points, 1.5);
  ASSERT_TRUE(p.ok()) << p.status();
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = 0; j < 4; ++j) {
      EXPECT_NEAR((*p)[i][j], i == j ? 0.0 : 1.0 / 3.0, 1e-12);
    }
  }
}

TsneOptions WithPerplexity(double perplexity) {
  TsneOptions o;
  o.perplexity = perplexity;
  return o;
}

TEST(TsneTest, RejectsBadInput) {
  const Matrix good = GaussianClusters(1, 10, 3, 0.0, 1, nullptr);
  auto expect_invalid = [](const absl::Status& s, const char* what) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(what));
  };
  Matrix ragged = good;
  ragged[4].pop_back();
  expect_invalid(Tsne(ragged, WithPerplexity(3)).status(), "ragged");
  Matrix nan = good;
  nan[2][1] = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(Tsne(nan, WithPerplexity(3)).status(), "[2][1] is not finite");
  Matrix inf = good;
  inf[0][0] = std::numeric_limits<double>::infinity();
  expect_invalid(Tsne(inf, WithPerplexity(3)).status(), "not finite");
  expect_invalid(Tsne({{1.0, 2.0}}, WithPerplexity(3)).status(), "at least 2");
  expect_invalid(Tsne({}, {}).status(), "empty");
  expect_invalid(Tsne(good, WithPerplexity(9)).status(), "N - 1 = 9");
  expect_invalid(Tsne(good, WithPerplexity(0)).status(), "perplexity");
  expect_invalid(internal::ConditionalProbabilities(good, 30).status(),
                 "N - 1");
  TsneOptions o = WithPerplexity(3);
  o.iterations = -1;
  expect_invalid(Tsne(good, o).status(), "iterations");
  o = WithPerplexity(3);
  o.learning_rate = 0;
  expect_invalid(Tsne(good, o).status(), "learning_rate");
  o = WithPerplexity(3);
  o.early_exaggeration = -1;
  expect_invalid(Tsne(good, o).status(), "early_exaggeration");
  o = WithPerplexity(3);
  o.exaggeration_iterations = -1;
  expect_invalid(Tsne(good, o).status(), "exaggeration_iterations");
}

}  // namespace
}  // namespace vte
