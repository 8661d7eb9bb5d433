// Out-of-distribution scores of trajectory embeddings and their calibration
// (manifest.ood, OodScore in Embed answers). Three candidate scores, larger
// = further from the training distribution:
//   MAHALANOBIS  sqrt((mu - m)^T P (mu - m)) of the posterior mean, with m
//                and P the mean and inverse covariance of the training
//                split's posterior means
//   PRIOR_KL     KL(q(e | tau) || N(0, I))
//   ACTION_NLL   minus the decoder's mean per-step log p(a_t | x_t, mu)
// Calibration keeps the sorted scores of held-out in-distribution
// trajectories; a score's quantile among them and the 95th / 99th
// percentiles say how unusual a trajectory is. Torch-free.
#ifndef VTE_SEARCH_OOD_SCORE_H_
#define VTE_SEARCH_OOD_SCORE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/models/bundle.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/vte_service.pb.h"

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

// The score `kind` of trajectories whose posteriors are mu / logvar
// (N x embedding_dim); `calibration` supplies the Mahalanobis fit.
// ACTION_NLL runs the bundle's decoder.
absl::Status ComputeOodScores(const Bundle& bundle,
                              absl::Span<const TrajectoryInput> trajs,
                              absl::Span<const float> mu,
                              absl::Span<const float> logvar,
                              vte::v1::OodCalibration::Score kind,
                              const vte::v1::OodCalibration& calibration,
                              std::vector<float>* scores);

// Fills the calibration fields of `c` (calibration_scores sorted, the 95th
// and 99th percentiles, calibration_set) from held-out in-distribution
// scores. InvalidArgument if there are none or one is not finite.
absl::Status SetCalibration(std::vector<float> held_out_scores,
                            const std::string& set_name,
                            vte::v1::OodCalibration* c);

// The `q`-quantile (0..1) of sorted values, linearly interpolated.
double Quantile(absl::Span<const float> sorted, double q);

// `score` against the calibration: quantile and threshold flags.
vte::v1::OodScore DescribeOodScore(float score,
                                   const vte::v1::OodCalibration& c);

// Checks a manifest's calibration against its embedding_dim; the error
// names the field.
absl::Status ValidateOodCalibration(const vte::v1::OodCalibration& c,
                                    int embedding_dim);

// Area under the ROC curve of separating `out` (positives) from `in` by
// score: P(out > in) + P(out == in) / 2.
double Auroc(absl::Span<const float> in, absl::Span<const float> out);

}  // namespace vte

#endif  // VTE_SEARCH_OOD_SCORE_H_
