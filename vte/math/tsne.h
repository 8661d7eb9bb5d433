// Exact t-SNE (van der Maaten & Hinton, 2008) to two dimensions, for plots
// of trajectory embeddings in the evaluation report.
//
// Gaussian input affinities, each point's bandwidth searched (Newton steps
// inside a bisection bracket) to match the perplexity, symmetrised;
// Student-t (one degree of freedom) output affinities; gradient descent with
// momentum (0.5 for the first 250 iterations, 0.8 after), per-coordinate
// adaptive gains (+0.2 while the gradient opposes the last step, i.e. the
// coordinate keeps going downhill, x0.8 otherwise, floored at 0.01) and early
// exaggeration of P. The learning rate is a fixed 200 by default (not the
// "auto" max(N / exaggeration / 4, 50) rule). Every pair is summed exactly:
// O(N^2) time per iteration and O(N^2) memory, meant for N up to a few
// thousand.
//
// Deterministic given the inputs and the seed; thread-compatible.
#ifndef VTE_MATH_TSNE_H_
#define VTE_MATH_TSNE_H_

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct TsneOptions {
  double perplexity = 30;  // effective neighbours per point; < N - 1
  int iterations = 1000;
  double learning_rate = 200;
  double early_exaggeration = 12;  // P is multiplied by this at first
  int exaggeration_iterations = 250;
  uint64_t seed = 1;  // of the N(0, 1e-4^2) initial embedding (vte::Rng)
};

// Embeds `points` (N rows of equal dimension) in the plane. InvalidArgument
// for fewer than 2 points, ragged rows, non-finite values, perplexity not in
// (0, N - 1), or bad optimiser options; Internal if the optimisation
// diverges to non-finite coordinates.
absl::StatusOr<std::vector<std::array<double, 2>>> Tsne(
    const std::vector<std::vector<double>>& points,
    const TsneOptions& options = {});

namespace internal {

// The conditional probabilities p_{j|i} (N x N, zero diagonal, rows summing
// to 1) of the Gaussian kernel whose bandwidth for row i is chosen so that
// the row's perplexity exp(-sum_j p_{j|i} ln p_{j|i}) equals `perplexity`
// (to ~1e-10 relative; a point with all others at the same distance gets a
// uniform row whatever the bandwidth). Same input checks as Tsne.
absl::StatusOr<std::vector<std::vector<double>>> ConditionalProbabilities(
    const std::vector<std::vector<double>>& points, double perplexity);

}  // namespace internal
}  // namespace vte

#endif  // VTE_MATH_TSNE_H_
