#include "vte/math/tsne.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "vte/math/point_set.h"
#include "vte/util/random.h"

namespace vte {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMomentumSwitchIteration = 250;
constexpr double kInitialMomentum = 0.5;
constexpr double kFinalMomentum = 0.8;
constexpr double kMinGain = 0.01;
constexpr double kInitialStd = 1e-4;
// Entropy tolerance (nats) of the bandwidth search: perplexity to ~1e-10
// relative.
constexpr double kEntropyTolerance = 1e-10;
constexpr int kMaxBandwidthSteps = 200;

// Validates the points and the perplexity; returns the dimension.
absl::StatusOr<int> CheckInput(const std::vector<std::vector<double>>& points,
                               double perplexity) {
  absl::StatusOr<int> dim = CheckPointSet(points, "t-SNE points", 2);
  if (!dim.ok()) return dim.status();
  const double n = static_cast<double>(points.size());
  if (!std::isfinite(perplexity) || perplexity <= 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("t-SNE perplexity must be > 0, got ", perplexity));
  }
  if (perplexity >= n - 1.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "t-SNE perplexity ", perplexity, " must be < N - 1 = ", n - 1.0,
        " (N = number of points)"));
  }
  return dim;
}

// n x n squared Euclidean distances, row-major.
std::vector<double> SquaredDistances(
    const std::vector<std::vector<double>>& points) {
  const size_t n = points.size(), dim = points[0].size();
  std::vector<double> d(n * n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      double s = 0.0;
      for (size_t k = 0; k < dim; ++k) {
        const double x = points[i][k] - points[j][k];
        s += x * x;
      }
      d[i * n + j] = s;
      d[j * n + i] = s;
    }
  }
  return d;
}

// Row i of p_{j|i} into `p` (length n) from row i of the squared distances.
// The bandwidth beta = 1 / (2 sigma^2) is found by Newton steps on the
// entropy H(beta) (dH/dbeta = -beta Var_p[d]), kept inside a bracket that
// falls back to doubling or bisection. Distances are shifted by the
// smallest one so that the nearest neighbour's weight is exactly 1 and the
// sum cannot underflow.
void ConditionalRow(const double* d, size_t n, size_t i, double log_perplexity,
                    double* p) {
  double d_min = kInf, d_mean = 0.0;
  for (size_t j = 0; j < n; ++j) {
    if (j == i) continue;
    d_min = std::min(d_min, d[j]);
    d_mean += d[j];
  }
  d_mean = d_mean / static_cast<double>(n - 1) - d_min;
  double beta = d_mean > 0.0 ? 1.0 / d_mean : 1.0;
  double lo = 0.0, hi = kInf, sum = 1.0;
  for (int step = 0; step < kMaxBandwidthSteps; ++step) {
    double m1 = 0.0, m2 = 0.0;
    sum = 0.0;
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double s = d[j] - d_min;
      const double w = std::exp(-beta * s);
      p[j] = w;
      sum += w;
      m1 += w * s;
      m2 += w * s * s;
    }
    m1 /= sum;
    m2 /= sum;
    const double excess = std::log(sum) + beta * m1 - log_perplexity;
    if (std::abs(excess) < kEntropyTolerance) break;
    // too flat (entropy too high): sharpen, i.e. raise beta
    if (excess > 0.0) {
      lo = beta;
    } else {
      hi = beta;
    }
    const double slope = -beta * (m2 - m1 * m1);
    const double newton = slope < 0.0 ? beta - excess / slope : -1.0;
    if (newton > lo && newton < hi) {
      beta = newton;
    } else {
      beta = hi == kInf ? 2.0 * beta : 0.5 * (lo + hi);
    }
  }
  for (size_t j = 0; j < n; ++j) p[j] /= sum;
  p[i] = 0.0;
}

// All rows of p_{j|i}, n x n row-major.
std::vector<double> ConditionalMatrix(
    const std::vector<std::vector<double>>& points, double perplexity) {
  const size_t n = points.size();
  const std::vector<double> d = SquaredDistances(points);
  std::vector<double> p(n * n);
  const double log_perplexity = std::log(perplexity);
  for (size_t i = 0; i < n; ++i) {
    ConditionalRow(&d[i * n], n, i, log_perplexity, &p[i * n]);
  }
  return p;
}

absl::Status CheckOptions(const TsneOptions& o) {
  if (o.iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("t-SNE iterations must be >= 0, got ", o.iterations));
  }
  if (!std::isfinite(o.learning_rate) || o.learning_rate <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "t-SNE learning_rate must be finite and > 0, got ", o.learning_rate));
  }
  if (!std::isfinite(o.early_exaggeration) || o.early_exaggeration <= 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("t-SNE early_exaggeration must be finite and > 0, got ",
                     o.early_exaggeration));
  }
  if (o.exaggeration_iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("t-SNE exaggeration_iterations must be >= 0, got ",
                     o.exaggeration_iterations));
  }
  return absl::OkStatus();
}

}  // namespace

namespace internal {

absl::StatusOr<std::vector<std::vector<double>>> ConditionalProbabilities(
    const std::vector<std::vector<double>>& points, double perplexity) {
  if (absl::StatusOr<int> dim = CheckInput(points, perplexity); !dim.ok()) {
    return dim.status();
  }
  const size_t n = points.size();
  const std::vector<double> p = ConditionalMatrix(points, perplexity);
  std::vector<std::vector<double>> rows(n);
  for (size_t i = 0; i < n; ++i) {
    rows[i].assign(p.begin() + i * n, p.begin() + (i + 1) * n);
  }
  return rows;
}

}  // namespace internal

absl::StatusOr<std::vector<std::array<double, 2>>> Tsne(
    const std::vector<std::vector<double>>& points,
    const TsneOptions& options) {
  if (absl::StatusOr<int> dim = CheckInput(points, options.perplexity);
      !dim.ok()) {
    return dim.status();
  }
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  const size_t n = points.size();

  // Joint P_ij = (p_{j|i} + p_{i|j}) / 2N, kept as the packed upper
  // triangle (i < j, row by row): the gradient visits each pair once.
  std::vector<double> p_upper;
  {
    const std::vector<double> cond =
        ConditionalMatrix(points, options.perplexity);
    p_upper.reserve(n * (n - 1) / 2);
    const double scale = 1.0 / (2.0 * static_cast<double>(n));
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        p_upper.push_back((cond[i * n + j] + cond[j * n + i]) * scale);
      }
    }
  }

  // The embedding and the optimiser state, one array per coordinate.
  std::vector<double> y[2], update[2], gain[2], attract[2], repulse[2];
  Rng rng(options.seed);
  for (int c = 0; c < 2; ++c) {
    y[c].resize(n);
    update[c].assign(n, 0.0);
    gain[c].assign(n, 1.0);
    attract[c].resize(n);
    repulse[c].resize(n);
  }
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 2; ++c) y[c][i] = kInitialStd * rng.Normal();
  }

  for (int it = 0; it < options.iterations; ++it) {
    // dC/dy_i = 4 sum_j (x P_ij - q_ij / Z) q_ij (y_i - y_j) with
    // q_ij = 1 / (1 + |y_i - y_j|^2), Z = sum_{k != l} q_kl and x the
    // exaggeration: the attractive sum (P q) and the repulsive sum (q^2)
    // are gathered in one pass over the pairs and Z divides at the end.
    for (int c = 0; c < 2; ++c) {
      std::fill(attract[c].begin(), attract[c].end(), 0.0);
      std::fill(repulse[c].begin(), repulse[c].end(), 0.0);
    }
    double* const ax = attract[0].data();
    double* const ay = attract[1].data();
    double* const rx = repulse[0].data();
    double* const ry = repulse[1].data();
    const double* const yx = y[0].data();
    const double* const yy = y[1].data();
    const double* pij = p_upper.data();
    double z = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const double xi = yx[i], yi = yy[i];
      double axi = 0.0, ayi = 0.0, rxi = 0.0, ryi = 0.0, zi = 0.0;
      for (size_t j = i + 1; j < n; ++j, ++pij) {
        const double dx = xi - yx[j], dy = yi - yy[j];
        const double q = 1.0 / (1.0 + dx * dx + dy * dy);
        const double a = *pij * q, r = q * q;
        zi += q;
        axi += a * dx;
        ayi += a * dy;
        rxi += r * dx;
        ryi += r * dy;
        ax[j] -= a * dx;
        ay[j] -= a * dy;
        rx[j] -= r * dx;
        ry[j] -= r * dy;
      }
      ax[i] += axi;
      ay[i] += ayi;
      rx[i] += rxi;
      ry[i] += ryi;
      z += zi;
    }
    z *= 2.0;  // each unordered pair counted once above

    const double exaggeration =
        it < options.exaggeration_iterations ? options.early_exaggeration : 1.0;
    const double momentum =
        it < kMomentumSwitchIteration ? kInitialMomentum : kFinalMomentum;
    for (int c = 0; c < 2; ++c) {
      double* const yc = y[c].data();
      double* const uc = update[c].data();
      double* const gc = gain[c].data();
      const double* const att = attract[c].data();
      const double* const rep = repulse[c].data();
      double mean = 0.0;
      for (size_t i = 0; i < n; ++i) {
        const double grad = 4.0 * (exaggeration * att[i] - rep[i] / z);
        // grow the gain while the coordinate keeps going downhill (the
        // gradient opposes the last step), shrink it once it overshoots
        gc[i] =
            grad * uc[i] < 0.0 ? gc[i] + 0.2 : std::max(gc[i] * 0.8, kMinGain);
        uc[i] = momentum * uc[i] - options.learning_rate * gc[i] * grad;
        yc[i] += uc[i];
        mean += yc[i];
      }
      mean /= static_cast<double>(n);
      for (size_t i = 0; i < n; ++i) yc[i] -= mean;
    }
  }

  std::vector<std::array<double, 2>> out(n);
  for (size_t i = 0; i < n; ++i) {
    out[i] = {y[0][i], y[1][i]};
    if (!std::isfinite(out[i][0]) || !std::isfinite(out[i][1])) {
      return absl::InternalError(absl::StrCat(
          "t-SNE diverged: point ", i,
          " has non-finite coordinates (try a smaller learning_rate)"));
    }
  }
  return out;
}

}  // namespace vte
