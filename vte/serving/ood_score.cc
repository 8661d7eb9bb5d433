#include "vte/serving/ood_score.h"

#include <algorithm>
#include <cmath>

namespace vte {

using vte::v1::OodCalibration;

absl::Status ComputeOodScores(const Bundle& bundle,
                              absl::Span<const TrajectoryInput> trajs,
                              absl::Span<const float> mu,
                              absl::Span<const float> logvar,
                              OodCalibration::Score kind,
                              const OodCalibration& calibration,
                              std::vector<float>* scores) {
  const int dim = bundle.manifest().embedding_dim();
  switch (kind) {
    case OodCalibration::MAHALANOBIS: {
      GaussianFit fit;
      fit.mean.assign(calibration.mean().begin(), calibration.mean().end());
      fit.precision.assign(calibration.precision().begin(),
                           calibration.precision().end());
      if (static_cast<int>(fit.mean.size()) != dim ||
          static_cast<int>(fit.precision.size()) != dim * dim) {
        return absl::FailedPreconditionError(
            "ood: the Mahalanobis fit does not match embedding_dim");
      }
      *scores = MahalanobisDistances(mu, dim, fit);
      return absl::OkStatus();
    }
    case OodCalibration::PRIOR_KL:
      *scores = PriorKl(mu, logvar, dim);
      return absl::OkStatus();
    case OodCalibration::ACTION_NLL: {
      std::vector<float> ll;
      if (auto s = bundle.ActionLogLikelihood(trajs, mu, &ll); !s.ok())
        return s;
      scores->resize(ll.size());
      for (size_t i = 0; i < ll.size(); ++i) (*scores)[i] = -ll[i];
      return absl::OkStatus();
    }
    default:
      return absl::FailedPreconditionError("ood: no score kind set");
  }
}

vte::v1::OodScore DescribeOodScore(float score, const OodCalibration& c) {
  vte::v1::OodScore out;
  out.set_score(score);
  const auto& cal = c.calibration_scores();
  const auto below = std::lower_bound(cal.begin(), cal.end(), score);
  out.set_calibration_quantile(
      cal.empty() ? 0.0f
                  : static_cast<float>(below - cal.begin()) / cal.size());
  out.set_beyond_p95(score > c.threshold_p95());
  out.set_beyond_p99(score > c.threshold_p99());
  return out;
}

}  // namespace vte
