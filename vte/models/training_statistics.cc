#include "vte/models/training_statistics.h"

namespace vte {

ColumnStatistics TrainingColumnStatistics(const torch::Tensor& x,
                                          const std::vector<int>& rows) {
  const torch::Tensor index =
      torch::tensor(std::vector<int64_t>(rows.begin(), rows.end()));
  const torch::Tensor r = x.index_select(0, index);
  return {r.mean(0), r.std(0, /*unbiased=*/false).clamp_min(1e-6)};
}

vte::v1::Standardization ToStandardization(const ColumnStatistics& s) {
  const torch::Tensor mean = s.mean.to(torch::kFloat32).contiguous();
  const torch::Tensor sd = s.std.to(torch::kFloat32).contiguous();
  vte::v1::Standardization st;
  for (int64_t d = 0; d < mean.numel(); ++d) {
    st.add_mean(mean.data_ptr<float>()[d]);
    st.add_std(sd.data_ptr<float>()[d]);
  }
  return st;
}

}  // namespace vte
