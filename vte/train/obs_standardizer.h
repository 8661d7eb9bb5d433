// Observation standardisation for the learners that train on standardised
// inputs (IQ-Learn, behaviour cloning): x' = (x - mean) * (1 / std) per
// dimension, from a Standardization message, or the identity without one.
// The constants are built once, as floats and as tensors, so the hot loops
// neither allocate nor convert.
//
// The served path (Bundle) divides by std instead; the two agree to within
// a float rounding, and each stays as the results it produced were measured.
#ifndef VTE_TRAIN_OBS_STANDARDIZER_H_
#define VTE_TRAIN_OBS_STANDARDIZER_H_

#include <torch/torch.h>

#include <cstddef>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

class ObsStandardizer {
 public:
  // `stats` null: the identity. Otherwise it must hold obs_dim means and
  // obs_dim positive standard deviations.
  static absl::StatusOr<ObsStandardizer> Create(
      const vte::v1::Standardization* stats, int obs_dim);

  bool identity() const { return identity_; }
  int obs_dim() const { return static_cast<int>(mean_.size()); }

  // out[d] for the obs_dim values of x (float or double).
  template <typename T>
  void Apply(absl::Span<const T> x, float* out) const {
    for (size_t d = 0; d < mean_.size(); ++d)
      out[d] = (static_cast<float>(x[d]) - mean_[d]) * inv_std_[d];
  }
  // [..., obs_dim] float32.
  torch::Tensor Apply(const torch::Tensor& x) const;

 private:
  ObsStandardizer(std::vector<float> mean, std::vector<float> inv_std,
                  bool identity);

  std::vector<float> mean_, inv_std_;
  torch::Tensor mean_t_, inv_std_t_;
  bool identity_;
};

}  // namespace vte

#endif  // VTE_TRAIN_OBS_STANDARDIZER_H_
