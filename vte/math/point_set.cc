#include "vte/math/point_set.h"

#include <algorithm>
#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace vte {

absl::StatusOr<int> CheckPointSet(
    const std::vector<std::vector<double>>& points, absl::string_view name,
    int min_rows) {
  min_rows = std::max(min_rows, 1);
  if (points.size() < static_cast<size_t>(min_rows)) {
    return absl::InvalidArgumentError(
        points.empty() ? absl::StrCat(name, " is empty")
                       : absl::StrCat(name, " has ", points.size(),
                                      " points, needs at least ", min_rows));
  }
  const size_t dim = points[0].size();
  if (dim == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, "[0] is empty (points need at least 1 coordinate)"));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (points[i].size() != dim) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, " is ragged: ", name, "[", i, "] has ",
                       points[i].size(), " values, ", name, "[0] has ", dim));
    }
    for (size_t j = 0; j < dim; ++j) {
      if (!std::isfinite(points[i][j])) {
        return absl::InvalidArgumentError(absl::StrCat(
            name, "[", i, "][", j, "] is not finite (", points[i][j], ")"));
      }
    }
  }
  return static_cast<int>(dim);
}

}  // namespace vte
