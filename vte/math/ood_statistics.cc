#include "vte/math/ood_statistics.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/math/pca.h"

namespace vte {

using vte::v1::OodCalibration;

std::vector<float> PriorKl(absl::Span<const float> mu,
                           absl::Span<const float> logvar, int dim) {
  const size_t n = mu.size() / dim;
  std::vector<float> kl(n);
  for (size_t i = 0; i < n; ++i) {
    double s = 0;
    for (int j = 0; j < dim; ++j) {
      const double m = mu[i * dim + j], lv = logvar[i * dim + j];
      s += 0.5 * (std::exp(lv) + m * m - 1.0 - lv);
    }
    kl[i] = static_cast<float>(s);
  }
  return kl;
}

absl::StatusOr<GaussianFit> FitGaussian(absl::Span<const float> points, int dim,
                                        double ridge) {
  if (dim <= 0 || points.size() % dim != 0 ||
      points.size() / dim < static_cast<size_t>(2)) {
    return absl::InvalidArgumentError(
        absl::StrCat("FitGaussian: needs at least 2 points of ", dim,
                     " dims, got ", points.size(), " values"));
  }
  const size_t n = points.size() / dim;
  std::vector<double> mean(dim, 0.0);
  for (size_t i = 0; i < n; ++i)
    for (int j = 0; j < dim; ++j) mean[j] += points[i * dim + j];
  for (double& m : mean) m /= n;
  std::vector<std::vector<double>> cov(dim, std::vector<double>(dim, 0.0));
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) {
      const double da = points[i * dim + a] - mean[a];
      for (int b = 0; b < dim; ++b)
        cov[a][b] += da * (points[i * dim + b] - mean[b]);
    }
  }
  double trace = 0;
  for (int a = 0; a < dim; ++a) {
    for (int b = 0; b < dim; ++b) cov[a][b] /= (n - 1);
    trace += cov[a][a];
  }
  const double eps = std::max(ridge * trace / dim, 1e-12);
  // P = V diag(1 / (lambda + eps)) V^T from the symmetric eigen-decomposition
  const internal::SymmetricEigenResult eig = internal::SymmetricEigen(cov);
  GaussianFit fit;
  fit.mean.assign(mean.begin(), mean.end());
  fit.precision.assign(static_cast<size_t>(dim) * dim, 0.0f);
  for (int a = 0; a < dim; ++a) {
    for (int b = 0; b < dim; ++b) {
      double s = 0;
      for (int k = 0; k < dim; ++k) {
        s += eig.vectors[k][a] * eig.vectors[k][b] /
             (std::max(eig.values[k], 0.0) + eps);
      }
      fit.precision[a * dim + b] = static_cast<float>(s);
    }
  }
  return fit;
}

std::vector<float> MahalanobisDistances(absl::Span<const float> points, int dim,
                                        const GaussianFit& fit) {
  const size_t n = points.size() / dim;
  std::vector<float> out(n);
  std::vector<double> d(dim);
  for (size_t i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j) d[j] = points[i * dim + j] - fit.mean[j];
    double s = 0;
    for (int a = 0; a < dim; ++a) {
      double row = 0;
      for (int b = 0; b < dim; ++b) row += fit.precision[a * dim + b] * d[b];
      s += d[a] * row;
    }
    out[i] = static_cast<float>(std::sqrt(std::max(0.0, s)));
  }
  return out;
}

double Quantile(absl::Span<const float> sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = std::clamp(q, 0.0, 1.0) * (sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - lo) * (sorted[hi] - sorted[lo]);
}

absl::Status SetCalibration(std::vector<float> scores,
                            const std::string& set_name, OodCalibration* c) {
  if (scores.empty()) {
    return absl::InvalidArgumentError("ood calibration: no held-out scores");
  }
  for (float s : scores) {
    if (!std::isfinite(s)) {
      return absl::InvalidArgumentError(
          "ood calibration: a held-out score is not finite");
    }
  }
  std::sort(scores.begin(), scores.end());
  c->set_threshold_p95(static_cast<float>(Quantile(scores, 0.95)));
  c->set_threshold_p99(static_cast<float>(Quantile(scores, 0.99)));
  c->mutable_calibration_scores()->Assign(scores.begin(), scores.end());
  c->set_calibration_set(set_name);
  return absl::OkStatus();
}

absl::Status ValidateOodCalibration(const OodCalibration& c,
                                    int embedding_dim) {
  auto bad = [](const std::string& what) {
    return absl::InvalidArgumentError(absl::StrCat("manifest: ood.", what));
  };
  if (c.score() == OodCalibration::SCORE_UNSPECIFIED) {
    return bad("score must be set");
  }
  if (c.score() == OodCalibration::MAHALANOBIS &&
      (c.mean_size() != embedding_dim ||
       c.precision_size() != embedding_dim * embedding_dim)) {
    return bad(absl::StrCat("mean / precision need ", embedding_dim, " and ",
                            embedding_dim * embedding_dim, " values, have ",
                            c.mean_size(), " and ", c.precision_size()));
  }
  if (c.calibration_scores().empty())
    return bad("calibration_scores must not be empty");
  if (!std::is_sorted(c.calibration_scores().begin(),
                      c.calibration_scores().end())) {
    return bad("calibration_scores must be ascending");
  }
  return absl::OkStatus();
}

double Auroc(absl::Span<const float> in, absl::Span<const float> out) {
  if (in.empty() || out.empty()) return std::nan("");
  // rank statistic: sort both, count pairs by a merge
  std::vector<float> a(in.begin(), in.end()), b(out.begin(), out.end());
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  double wins = 0;
  for (float x : b) {
    const auto lo = std::lower_bound(a.begin(), a.end(), x);
    const auto hi = std::upper_bound(lo, a.end(), x);
    wins += (lo - a.begin()) + 0.5 * (hi - lo);
  }
  return wins / (static_cast<double>(a.size()) * b.size());
}

}  // namespace vte
