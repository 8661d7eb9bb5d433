// The statistics behind the out-of-distribution scores of trajectory
// embeddings (manifest.ood): Gaussian fits and Mahalanobis distances, the KL
// to the prior, quantiles, AUROC, and the calibration record the manifest
// keeps (sorted held-out scores and their 95th / 99th percentiles).
// Torch-free, stateless, thread-compatible.
#ifndef VTE_MATH_OOD_STATISTICS_H_
#define VTE_MATH_OOD_STATISTICS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// KL(N(mu, diag exp(logvar)) || N(0, I)) per row (mu, logvar: N x dim).
std::vector<float> PriorKl(absl::Span<const float> mu,
                           absl::Span<const float> logvar, int dim);

struct GaussianFit {
  std::vector<float> mean;       // dim
  std::vector<float> precision;  // dim x dim, row-major
};

// Mean and inverse covariance of `points` (N x dim, N >= 2). The covariance
// is regularised with `ridge` x its mean variance on the diagonal, so that a
// collapsed dimension does not make the inverse explode.
absl::StatusOr<GaussianFit> FitGaussian(absl::Span<const float> points, int dim,
                                        double ridge = 1e-3);

// Mahalanobis distance of each row of `points` to `fit`.
std::vector<float> MahalanobisDistances(absl::Span<const float> points, int dim,
                                        const GaussianFit& fit);

// The `q`-quantile (0..1) of sorted values, linearly interpolated.
double Quantile(absl::Span<const float> sorted, double q);

// Area under the ROC curve of separating `out` (positives) from `in` by
// score: P(out > in) + P(out == in) / 2.
double Auroc(absl::Span<const float> in, absl::Span<const float> out);

// Fills the calibration fields of `c` (calibration_scores sorted, the 95th
// and 99th percentiles, calibration_set) from held-out in-distribution
// scores. InvalidArgument if there are none or one is not finite.
absl::Status SetCalibration(std::vector<float> held_out_scores,
                            const std::string& set_name,
                            vte::v1::OodCalibration* c);

// Checks a manifest's calibration against its embedding_dim; the error
// names the field.
absl::Status ValidateOodCalibration(const vte::v1::OodCalibration& c,
                                    int embedding_dim);

}  // namespace vte

#endif  // VTE_MATH_OOD_STATISTICS_H_
