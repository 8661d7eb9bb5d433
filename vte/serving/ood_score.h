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
// The statistics live in vte/math/ood_statistics.h; this file scores
// trajectories through a servable and describes a score for the Embed
// answer. Thread safety: as the bundle's const methods.
#ifndef VTE_SERVING_OOD_SCORE_H_
#define VTE_SERVING_OOD_SCORE_H_

#include <vector>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "vte/math/ood_statistics.h"
#include "vte/serving/servable.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/vte_service.pb.h"

namespace vte {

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

// `score` against the calibration: quantile and threshold flags.
vte::v1::OodScore DescribeOodScore(float score,
                                   const vte::v1::OodCalibration& c);

}  // namespace vte

#endif  // VTE_SERVING_OOD_SCORE_H_
