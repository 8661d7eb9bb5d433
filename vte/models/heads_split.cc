#include "vte/models/heads_split.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/util/random.h"

namespace vte {

absl::Status ValidateHeadsConfig(const vte::v1::HeadsConfig& c) {
  auto bad = [](const char* field, const char* why) {
    return absl::InvalidArgumentError(
        absl::StrCat("HeadsConfig.", field, " ", why));
  };
  if (c.hidden_size() == 0)
    return bad("hidden", "needs at least one layer width");
  for (int h : c.hidden()) {
    if (h <= 0) return bad("hidden", "widths must be positive");
  }
  if (!(c.lr() > 0)) return bad("lr", "must be positive");
  if (c.batch_size() <= 0) return bad("batch_size", "must be positive");
  if (c.epochs() <= 0) return bad("epochs", "must be positive");
  if (c.test_trajectories() <= 0)
    return bad("test_trajectories", "must be positive");
  if (!(c.validation_fraction() > 0 && c.validation_fraction() < 1)) {
    return bad("validation_fraction", "must be in (0, 1)");
  }
  return absl::OkStatus();
}

namespace {

// Splits `total` into per-level counts proportional to `sizes` (largest
// remainders first, ties to the lower level), never above a level's size.
std::vector<int> Apportion(const std::vector<int>& sizes, int total) {
  const int n = std::accumulate(sizes.begin(), sizes.end(), 0);
  std::vector<int> counts(sizes.size(), 0);
  std::vector<std::pair<double, int>> remainders;
  int given = 0;
  for (size_t l = 0; l < sizes.size(); ++l) {
    const double exact =
        n > 0 ? static_cast<double>(total) * sizes[l] / n : 0.0;
    counts[l] = static_cast<int>(std::floor(exact));
    given += counts[l];
    remainders.push_back({-(exact - counts[l]), static_cast<int>(l)});
  }
  std::sort(remainders.begin(), remainders.end());
  for (size_t i = 0; given < total && i < remainders.size(); ++i) {
    const int l = remainders[i].second;
    if (counts[l] < sizes[l]) {
      ++counts[l];
      ++given;
    }
  }
  return counts;
}

}  // namespace

absl::StatusOr<HeadsSplit> SplitForHeads(absl::Span<const int> levels,
                                         const vte::v1::HeadsConfig& config) {
  if (auto s = ValidateHeadsConfig(config); !s.ok()) return s;
  const int n = static_cast<int>(levels.size());
  if (config.test_trajectories() >= n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "HeadsConfig.test_trajectories ", config.test_trajectories(),
        " leaves nothing to train on out of ", n));
  }
  std::map<int, std::vector<int>> by_level;
  for (int i = 0; i < n; ++i) {
    if (levels[i] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("example ", i, " has no level"));
    }
    by_level[levels[i]].push_back(i);
  }
  Rng rng(config.seed() ^ 0x4EAD'5EED'0000'0001ULL);
  std::vector<std::vector<int>> groups;
  std::vector<int> sizes;
  for (auto& [level, members] : by_level) {
    // Fisher-Yates with the portable generator
    for (size_t i = members.size(); i > 1; --i)
      std::swap(members[i - 1], members[rng.UniformInt(i)]);
    groups.push_back(members);
    sizes.push_back(static_cast<int>(members.size()));
  }
  const std::vector<int> test = Apportion(sizes, config.test_trajectories());
  std::vector<int> rest(sizes.size());
  for (size_t l = 0; l < sizes.size(); ++l) rest[l] = sizes[l] - test[l];
  const int rest_total = std::accumulate(rest.begin(), rest.end(), 0);
  const int n_val = std::max(
      1,
      static_cast<int>(std::lround(rest_total * config.validation_fraction())));
  const std::vector<int> val = Apportion(rest, n_val);
  HeadsSplit split;
  for (size_t l = 0; l < groups.size(); ++l) {
    const auto& g = groups[l];
    split.test.insert(split.test.end(), g.begin(), g.begin() + test[l]);
    split.validation.insert(split.validation.end(), g.begin() + test[l],
                            g.begin() + test[l] + val[l]);
    split.train.insert(split.train.end(), g.begin() + test[l] + val[l],
                       g.end());
  }
  for (auto* part : {&split.train, &split.validation, &split.test})
    std::sort(part->begin(), part->end());
  if (split.train.empty())
    return absl::InvalidArgumentError("heads split: empty training split");
  return split;
}

}  // namespace vte
