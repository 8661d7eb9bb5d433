// Per-column statistics of a matrix's training rows, as every model here
// standardises its inputs, targets and embeddings: the mean and the
// population std, the std floored at 1e-6 so that a constant column (a
// collapsed embedding dimension) does not divide by zero.
#ifndef VTE_MODELS_TRAINING_STATISTICS_H_
#define VTE_MODELS_TRAINING_STATISTICS_H_

#include <torch/torch.h>

#include <vector>

#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct ColumnStatistics {
  torch::Tensor mean;  // [columns]
  torch::Tensor std;   // [columns], >= 1e-6
};

// Statistics of `x`'s rows listed in `rows` (x is [n, columns]).
ColumnStatistics TrainingColumnStatistics(const torch::Tensor& x,
                                          const std::vector<int>& rows);

// The same statistics as the manifest stores them.
vte::v1::Standardization ToStandardization(const ColumnStatistics& s);

}  // namespace vte

#endif  // VTE_MODELS_TRAINING_STATISTICS_H_
