#include "vte/train/obs_standardizer.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace vte {

absl::StatusOr<ObsStandardizer> ObsStandardizer::Create(
    const vte::v1::Standardization* stats, int obs_dim) {
  if (obs_dim <= 0)
    return absl::InvalidArgumentError(
        absl::StrCat("obs_dim must be positive, got ", obs_dim));
  std::vector<float> mean(obs_dim, 0.0f), inv_std(obs_dim, 1.0f);
  if (stats == nullptr)
    return ObsStandardizer(std::move(mean), std::move(inv_std), true);
  if (stats->mean_size() != obs_dim || stats->std_size() != obs_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "observation statistics must have ", obs_dim, " means and stds, got ",
        stats->mean_size(), " and ", stats->std_size()));
  }
  for (int d = 0; d < obs_dim; ++d) {
    if (!(stats->std(d) > 0.0f)) {
      return absl::InvalidArgumentError(
          absl::StrCat("observation statistics: std[", d, "] is ",
                       stats->std(d), ", must be positive"));
    }
    mean[d] = stats->mean(d);
    inv_std[d] = 1.0f / stats->std(d);
  }
  return ObsStandardizer(std::move(mean), std::move(inv_std), false);
}

ObsStandardizer::ObsStandardizer(std::vector<float> mean,
                                 std::vector<float> inv_std, bool identity)
    : mean_(std::move(mean)),
      inv_std_(std::move(inv_std)),
      mean_t_(torch::tensor(mean_)),
      inv_std_t_(torch::tensor(inv_std_)),
      identity_(identity) {}

torch::Tensor ObsStandardizer::Apply(const torch::Tensor& x) const {
  if (identity_) return x;
  return (x - mean_t_) * inv_std_t_;
}

}  // namespace vte
