// Principal component analysis of a point set, for the report's linear
// views of embeddings: the sample covariance matrix (divided by N - 1) and
// its eigen-decomposition by the cyclic Jacobi method, O(N dim^2 + dim^3)
// per call (meant for dim up to a few hundred).
//
// Deterministic given the inputs; thread-compatible.
#ifndef VTE_MATH_PCA_H_
#define VTE_MATH_PCA_H_

#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct PcaResult {
  std::vector<double> mean;  // dim
  // k x dim unit rows by decreasing variance; each row's sign is fixed so
  // that its largest-magnitude entry (the first such) is positive.
  std::vector<std::vector<double>> components;
  // k: the variance along each component over the total variance (0 when
  // all points coincide).
  std::vector<double> explained_variance_ratio;
  std::vector<std::vector<double>> projected;  // N x k: (x - mean) . c
};

// The top `k` principal components of `points` (N >= 2 rows of equal
// dimension, finite). InvalidArgument for fewer than 2 points, ragged or
// non-finite rows, or k outside [1, dim].
absl::StatusOr<PcaResult> Pca(const std::vector<std::vector<double>>& points,
                              int k);

namespace internal {

struct SymmetricEigenResult {
  std::vector<double> values;                // by decreasing value
  std::vector<std::vector<double>> vectors;  // unit rows, values[i]'s is [i]
};

// Eigen-decomposition of the symmetric matrix `a` (n x n; only symmetric
// input is meaningful) by cyclic Jacobi rotations until the off-diagonal
// part is below ~1e-15 of the matrix's norm.
SymmetricEigenResult SymmetricEigen(std::vector<std::vector<double>> a);

}  // namespace internal
}  // namespace vte

#endif  // VTE_MATH_PCA_H_
