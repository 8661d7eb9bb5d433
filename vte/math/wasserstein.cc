#include "vte/math/wasserstein.h"

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "vte/math/clustering.h"
#include "vte/math/point_set.h"

namespace vte {
namespace {

using PointSet = std::vector<std::vector<double>>;

absl::Status CheckOrder(int p) {
  if (p < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("Wasserstein order p must be >= 1, got ", p));
  }
  return absl::OkStatus();
}

// Both sets valid and of the same shape.
absl::Status CheckPair(const PointSet& a, absl::string_view a_name,
                       const PointSet& b, absl::string_view b_name) {
  absl::StatusOr<int> a_dim = CheckPointSet(a, a_name);
  if (!a_dim.ok()) return a_dim.status();
  absl::StatusOr<int> b_dim = CheckPointSet(b, b_name);
  if (!b_dim.ok()) return b_dim.status();
  if (a.size() != b.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        a_name, " has ", a.size(), " points but ", b_name, " has ", b.size(),
        " (exact transport with uniform weights needs equal sizes)"));
  }
  if (*a_dim != *b_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        a_name, " has dimension ", *a_dim, " but ", b_name, " has ", *b_dim));
  }
  return absl::OkStatus();
}

// W_p of two checked sets.
double Distance(const PointSet& a, const PointSet& b, int p) {
  const size_t n = a.size(), dim = a[0].size();
  std::vector<std::vector<double>> cost(n, std::vector<double>(n));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      double d2 = 0.0;
      for (size_t k = 0; k < dim; ++k) {
        const double x = a[i][k] - b[j][k];
        d2 += x * x;
      }
      cost[i][j] = p == 2   ? d2
                   : p == 1 ? std::sqrt(d2)
                            : std::pow(d2, 0.5 * static_cast<double>(p));
    }
  }
  const std::vector<int> match = SolveAssignment(cost);
  double total = 0.0;
  for (size_t i = 0; i < n; ++i) total += cost[i][match[i]];
  const double mean = total / static_cast<double>(n);
  return p == 1 ? mean : std::pow(mean, 1.0 / static_cast<double>(p));
}

}  // namespace

absl::StatusOr<double> WassersteinDistance(const PointSet& a, const PointSet& b,
                                           int p) {
  if (absl::Status s = CheckOrder(p); !s.ok()) return s;
  if (absl::Status s = CheckPair(a, "a", b, "b"); !s.ok()) return s;
  return Distance(a, b, p);
}

absl::StatusOr<std::vector<std::vector<double>>> WassersteinMatrix(
    const std::vector<PointSet>& sets, int p) {
  if (absl::Status s = CheckOrder(p); !s.ok()) return s;
  const size_t m = sets.size();
  for (size_t i = 0; i < m; ++i) {
    // every set against the first one (which is checked against itself)
    if (absl::Status s = CheckPair(sets[0], "sets[0]", sets[i],
                                   absl::StrCat("sets[", i, "]"));
        !s.ok()) {
      return s;
    }
  }
  std::vector<std::vector<double>> w(m, std::vector<double>(m, 0.0));
  for (size_t i = 0; i < m; ++i) {
    for (size_t j = i + 1; j < m; ++j) {
      w[i][j] = w[j][i] = Distance(sets[i], sets[j], p);
    }
  }
  return w;
}

}  // namespace vte
