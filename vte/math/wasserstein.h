// Exact Wasserstein distances between equal-size point sets with uniform
// weights, for comparing embedding distributions in the evaluation report.
// With n points on each side the optimal transport plan can be taken to be
// a permutation, so W_p is an assignment problem, solved exactly by the
// Hungarian algorithm (SolveAssignment): O(n^2 dim + n^3) per pair of sets.
//
// Deterministic given the inputs; thread-compatible.
#ifndef VTE_MATH_WASSERSTEIN_H_
#define VTE_MATH_WASSERSTEIN_H_

#include <vector>

#include "absl/status/statusor.h"

namespace vte {

// W_p between the empirical distributions of a and b (same size, same dim):
// (min over matchings pi of mean_i |a_i - b_pi(i)|^p)^(1/p), Euclidean.
// InvalidArgument for an empty, ragged or non-finite set, sets of different
// sizes or dimensions, or p < 1.
absl::StatusOr<double> WassersteinDistance(
    const std::vector<std::vector<double>>& a,
    const std::vector<std::vector<double>>& b, int p = 2);

// The symmetric matrix of W_p between every pair of `sets` (all of the same
// size and dimension), zero on the diagonal; empty for no sets. Same errors
// as WassersteinDistance, naming the set.
absl::StatusOr<std::vector<std::vector<double>>> WassersteinMatrix(
    const std::vector<std::vector<std::vector<double>>>& sets, int p = 2);

}  // namespace vte

#endif  // VTE_MATH_WASSERSTEIN_H_
