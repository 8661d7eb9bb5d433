#include "vte/math/pca.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "vte/math/point_set.h"

namespace vte {
namespace internal {

SymmetricEigenResult SymmetricEigen(std::vector<std::vector<double>> a) {
  const size_t n = a.size();
  // v's columns are the eigenvectors: v accumulates the rotations
  std::vector<std::vector<double>> v(n, std::vector<double>(n, 0.0));
  for (size_t i = 0; i < n; ++i) v[i][i] = 1.0;
  double norm2 = 0.0;
  for (const auto& row : a) {
    for (double x : row) norm2 += x * x;
  }
  constexpr int kMaxSweeps = 100;
  constexpr double kRelativeTolerance = 1e-15;
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    double off2 = 0.0;
    for (size_t p = 0; p < n; ++p) {
      for (size_t q = p + 1; q < n; ++q) off2 += 2.0 * a[p][q] * a[p][q];
    }
    if (off2 <= kRelativeTolerance * kRelativeTolerance * norm2) break;
    for (size_t p = 0; p < n; ++p) {
      for (size_t q = p + 1; q < n; ++q) {
        if (a[p][q] == 0.0) continue;
        // the rotation in the (p, q) plane that zeroes a[p][q]: t = tan(phi)
        // is the smaller root of t^2 + 2 theta t - 1 = 0
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0.0 ? 1.0 : -1.0) /
                         (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (size_t k = 0; k < n; ++k) {  // a <- a J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (size_t k = 0; k < n; ++k) {  // a <- J^T a
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        a[p][q] = a[q][p] = 0.0;
        for (size_t k = 0; k < n; ++k) {  // v <- v J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return a[x][x] > a[y][y]; });
  SymmetricEigenResult r;
  for (size_t i : order) {
    r.values.push_back(a[i][i]);
    std::vector<double> vec(n);
    for (size_t k = 0; k < n; ++k) vec[k] = v[k][i];
    r.vectors.push_back(std::move(vec));
  }
  return r;
}

}  // namespace internal

absl::StatusOr<PcaResult> Pca(const std::vector<std::vector<double>>& points,
                              int k) {
  absl::StatusOr<int> checked = CheckPointSet(points, "PCA points", 2);
  if (!checked.ok()) return checked.status();
  const int dim = *checked;
  if (k < 1 || k > dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("PCA k = ", k, " must be in [1, dim = ", dim, "]"));
  }
  const size_t n = points.size();

  PcaResult r;
  r.mean.assign(dim, 0.0);
  for (const auto& x : points) {
    for (int j = 0; j < dim; ++j) r.mean[j] += x[j];
  }
  for (double& m : r.mean) m /= static_cast<double>(n);
  std::vector<std::vector<double>> cov(dim, std::vector<double>(dim, 0.0));
  std::vector<double> centred(dim);
  for (const auto& x : points) {
    for (int j = 0; j < dim; ++j) centred[j] = x[j] - r.mean[j];
    for (int i = 0; i < dim; ++i) {
      for (int j = i; j < dim; ++j) cov[i][j] += centred[i] * centred[j];
    }
  }
  for (int i = 0; i < dim; ++i) {
    for (int j = i; j < dim; ++j) {
      cov[i][j] /= static_cast<double>(n - 1);
      cov[j][i] = cov[i][j];
    }
  }

  internal::SymmetricEigenResult eigen = internal::SymmetricEigen(cov);
  // rounding can leave a zero variance slightly negative
  double total = 0.0;
  for (double& value : eigen.values) {
    value = std::max(value, 0.0);
    total += value;
  }
  for (int c = 0; c < k; ++c) {
    std::vector<double>& vec = eigen.vectors[c];
    size_t largest = 0;
    for (size_t j = 1; j < vec.size(); ++j) {
      if (std::abs(vec[j]) > std::abs(vec[largest])) largest = j;
    }
    if (vec[largest] < 0.0) {
      for (double& x : vec) x = -x;
    }
    r.components.push_back(vec);
    r.explained_variance_ratio.push_back(total > 0.0 ? eigen.values[c] / total
                                                     : 0.0);
  }
  r.projected.assign(n, std::vector<double>(k, 0.0));
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < k; ++c) {
      double dot = 0.0;
      for (int j = 0; j < dim; ++j) {
        dot += (points[i][j] - r.mean[j]) * r.components[c][j];
      }
      r.projected[i][c] = dot;
    }
  }
  return r;
}

}  // namespace vte
