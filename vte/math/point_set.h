// The input check shared by the embedding-analysis functions: a point set is
// a non-empty list of equal-length, non-empty rows of finite values.
#ifndef VTE_MATH_POINT_SET_H_
#define VTE_MATH_POINT_SET_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace vte {

// Returns the dimension of `points`, or InvalidArgument naming `name` and the
// offending row or value: fewer than `min_rows` rows (at least 1), an empty
// first row, a row whose length differs from the first one's, a NaN or an
// infinity.
absl::StatusOr<int> CheckPointSet(
    const std::vector<std::vector<double>>& points, absl::string_view name,
    int min_rows = 1);

}  // namespace vte

#endif  // VTE_MATH_POINT_SET_H_
