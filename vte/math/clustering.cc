#include "vte/math/clustering.h"

#include <algorithm>
#include <cstddef>
#include <limits>

namespace vte {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double SquaredDistance(const std::vector<double>& a,
                       const std::vector<double>& b) {
  double d = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double x = a[i] - b[i];
    d += x * x;
  }
  return d;
}

// k-means++: the first centre uniformly, each next one with probability
// proportional to the squared distance to the nearest chosen centre.
std::vector<std::vector<double>> SeedPlusPlus(
    const std::vector<std::vector<double>>& points, int k, Rng& rng) {
  const size_t n = points.size();
  std::vector<std::vector<double>> centres;
  centres.push_back(points[rng.UniformInt(n)]);
  std::vector<double> nearest(n, kInf);
  while (static_cast<int>(centres.size()) < k) {
    double total = 0.0;
    for (size_t i = 0; i < n; ++i) {
      nearest[i] =
          std::min(nearest[i], SquaredDistance(points[i], centres.back()));
      total += nearest[i];
    }
    size_t pick = n - 1;
    if (total > 0.0) {
      double u = rng.Uniform() * total;
      for (size_t i = 0; i < n; ++i) {
        u -= nearest[i];
        if (u < 0.0) {
          pick = i;
          break;
        }
      }
    } else {
      pick = rng.UniformInt(n);  // all points coincide with a centre
    }
    centres.push_back(points[pick]);
  }
  return centres;
}

KMeansResult Lloyd(const std::vector<std::vector<double>>& points,
                   std::vector<std::vector<double>> centres,
                   int max_iterations) {
  const size_t n = points.size(), dim = points[0].size();
  const int k = static_cast<int>(centres.size());
  std::vector<int> assignment(n, -1);
  std::vector<double> dist(n, 0.0);
  for (int iter = 0; iter < std::max(1, max_iterations); ++iter) {
    // assign each point to its nearest centre
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      int best = 0;
      double best_d = kInf;
      for (int c = 0; c < k; ++c) {
        const double d = SquaredDistance(points[i], centres[c]);
        if (d < best_d) {
          best_d = d;
          best = c;
        }
      }
      dist[i] = best_d;
      if (assignment[i] != best) changed = true;
      assignment[i] = best;
    }
    if (!changed && iter > 0) break;
    // move each centre to the mean of its points
    std::vector<std::vector<double>> sums(k, std::vector<double>(dim, 0.0));
    std::vector<int> counts(k, 0);
    for (size_t i = 0; i < n; ++i) {
      ++counts[assignment[i]];
      for (size_t j = 0; j < dim; ++j) sums[assignment[i]][j] += points[i][j];
    }
    for (int c = 0; c < k; ++c) {
      if (counts[c] > 0) {
        for (size_t j = 0; j < dim; ++j) centres[c][j] = sums[c][j] / counts[c];
        continue;
      }
      // an emptied cluster takes the point farthest from its centre
      const size_t far =
          std::max_element(dist.begin(), dist.end()) - dist.begin();
      centres[c] = points[far];
      dist[far] = 0.0;
      assignment[far] = c;
    }
  }
  KMeansResult r;
  r.inertia = 0.0;
  for (size_t i = 0; i < n; ++i) {
    // final assignment against the final centres
    int best = 0;
    double best_d = kInf;
    for (int c = 0; c < k; ++c) {
      const double d = SquaredDistance(points[i], centres[c]);
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    assignment[i] = best;
    r.inertia += best_d;
  }
  r.assignment = std::move(assignment);
  r.centroids = std::move(centres);
  return r;
}

}  // namespace

KMeansResult KMeans(const std::vector<std::vector<double>>& points, int k,
                    Rng& rng, const KMeansOptions& options) {
  KMeansResult best;
  if (points.empty() || k <= 0) return best;
  k = std::min<int>(k, static_cast<int>(points.size()));
  best.inertia = kInf;
  for (int run = 0; run < std::max(1, options.restarts); ++run) {
    KMeansResult r =
        Lloyd(points, SeedPlusPlus(points, k, rng), options.max_iterations);
    if (r.inertia < best.inertia) best = std::move(r);
  }
  return best;
}

std::vector<int> SolveAssignment(const std::vector<std::vector<double>>& cost) {
  const int n = static_cast<int>(cost.size());
  if (n == 0) return {};
  const int m = static_cast<int>(cost[0].size());
  for (const auto& row : cost) {
    if (static_cast<int>(row.size()) != m) return {};
  }
  if (m == 0) return std::vector<int>(n, -1);
  if (n > m) {
    // solve the transpose: each column picks a row
    std::vector<std::vector<double>> t(m, std::vector<double>(n));
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) t[j][i] = cost[i][j];
    }
    const std::vector<int> row_of_col = SolveAssignment(t);
    std::vector<int> col_of_row(n, -1);
    for (int j = 0; j < m; ++j) col_of_row[row_of_col[j]] = j;
    return col_of_row;
  }

  // Shortest augmenting paths with row potentials u and column potentials v
  // (1-based; column 0 is a virtual start). row_of[j] is the row matched to
  // column j, 0 if none.
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<int> row_of(m + 1, 0), way(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    row_of[0] = i;
    int j0 = 0;
    std::vector<double> min_slack(m + 1, kInf);
    std::vector<bool> used(m + 1, false);
    do {
      used[j0] = true;
      const int i0 = row_of[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double slack = cost[i0 - 1][j - 1] - u[i0] - v[j];
        if (slack < min_slack[j]) {
          min_slack[j] = slack;
          way[j] = j0;
        }
        if (min_slack[j] < delta) {
          delta = min_slack[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[row_of[j]] += delta;
          v[j] -= delta;
        } else {
          min_slack[j] -= delta;
        }
      }
      j0 = j1;
    } while (row_of[j0] != 0);
    // flip the augmenting path
    do {
      const int j1 = way[j0];
      row_of[j0] = row_of[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (int j = 1; j <= m; ++j) {
    if (row_of[j] != 0) col_of_row[row_of[j] - 1] = j - 1;
  }
  return col_of_row;
}

double ClusteringError(const std::vector<int>& assigned,
                       const std::vector<int>& labels, int k) {
  if (assigned.size() != labels.size()) return 1.0;
  if (assigned.empty()) return 0.0;
  int size = std::max(k, 1);
  for (size_t i = 0; i < assigned.size(); ++i) {
    size = std::max({size, assigned[i] + 1, labels[i] + 1});
  }
  // contingency counts as negative costs: the assignment maximises agreement
  std::vector<std::vector<double>> cost(size, std::vector<double>(size, 0.0));
  for (size_t i = 0; i < assigned.size(); ++i) {
    if (assigned[i] < 0 || labels[i] < 0) continue;  // unknown: always an error
    cost[assigned[i]][labels[i]] -= 1.0;
  }
  const std::vector<int> match = SolveAssignment(cost);
  double agree = 0.0;
  for (int c = 0; c < size; ++c) {
    if (match[c] >= 0) agree -= cost[c][match[c]];
  }
  return 1.0 - agree / static_cast<double>(assigned.size());
}

}  // namespace vte
