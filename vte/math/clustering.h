// Clustering and assignment without libtorch: K-Means (k-means++ seeding,
// restarts), the Hungarian algorithm for the linear assignment problem, and
// the clustering error after the optimal matching of clusters to labels.
//
// Used for the skill extractor's model-selection signal (K-Means on pooled
// skill logits of held-out trajectories) and for exact Wasserstein distances
// between equal-size embedding sets (an optimal assignment).
//
// All functions are deterministic given their inputs (and the Rng state) and
// thread-compatible (no shared state).
#ifndef VTE_MATH_CLUSTERING_H_
#define VTE_MATH_CLUSTERING_H_

#include <vector>

#include "vte/util/random.h"

namespace vte {

struct KMeansOptions {
  int restarts = 10;  // independent k-means++ runs; the lowest inertia wins
  int max_iterations = 300;  // Lloyd iterations per run
};

struct KMeansResult {
  std::vector<int> assignment;  // cluster of each point, in [0, k)
  std::vector<std::vector<double>> centroids;  // k x dim
  double inertia = 0.0;  // sum of squared distances to the assigned centroid
};

// Clusters `points` (n rows of equal dimension) into min(k, n) clusters.
// Seeding is k-means++ with `rng`; an emptied cluster is re-seeded with the
// point farthest from its centroid. Empty input gives an empty result.
KMeansResult KMeans(const std::vector<std::vector<double>>& points, int k,
                    Rng& rng, const KMeansOptions& options = {});

// Minimum-cost assignment for an n x m cost matrix (rows of equal length,
// finite values), by the Hungarian algorithm with potentials in O(n^2 m)
// (the matrix is transposed internally when n > m). Returns the column of
// each row; with n > m, the n - m rows left without a column get -1. Every
// column is used at most once. A ragged matrix gives an empty result.
std::vector<int> SolveAssignment(const std::vector<std::vector<double>>& cost);

// Fraction of points misassigned after matching clusters to labels one to
// one so that the most points agree (Hungarian on the contingency table).
// `assigned` and `labels` hold values in [0, k) (larger values widen the
// table; a negative value counts as misassigned) and must have the same
// size; 0 for empty input, 1 on a size mismatch.
double ClusteringError(const std::vector<int>& assigned,
                       const std::vector<int>& labels, int k);

}  // namespace vte

#endif  // VTE_MATH_CLUSTERING_H_
