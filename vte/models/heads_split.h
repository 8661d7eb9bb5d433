// The train / validation / test split of the downstream heads (docs/method.md
// section 5), torch-free so that evaluation tools can reproduce it.
#ifndef VTE_MODELS_HEADS_SPLIT_H_
#define VTE_MODELS_HEADS_SPLIT_H_

#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// Indices (into the examples) of the heads' three splits.
struct HeadsSplit {
  std::vector<int> train;
  std::vector<int> validation;
  std::vector<int> test;
};

// docs/method.md section 5: `test_trajectories` examples for the test split,
// the rest split train / validation by `validation_fraction`; both cuts are
// stratified by level (each level gets its share, largest remainders first)
// and seeded. InvalidArgument if a level is negative or the sizes do not fit.
absl::StatusOr<HeadsSplit> SplitForHeads(absl::Span<const int> levels,
                                         const vte::v1::HeadsConfig& config);

absl::Status ValidateHeadsConfig(const vte::v1::HeadsConfig& config);

}  // namespace vte

#endif  // VTE_MODELS_HEADS_SPLIT_H_
