// Variable-length trajectories packed into padded tensors with a mask.
// Every sequence model here (LOVE, VTE, GCPC) consumes this; padding never
// contributes to a loss or a pooled value.
#ifndef VTE_MODELS_TRAJECTORY_BATCH_H_
#define VTE_MODELS_TRAJECTORY_BATCH_H_

#include <torch/torch.h>

#include <vector>

#include "absl/types/span.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// A trajectory as row-major float arrays: steps x obs_dim and steps x act_dim.
struct TrajectoryView {
  absl::Span<const float> obs;
  absl::Span<const float> act;
  int64_t steps = 0;
};

struct TrajectoryBatch {
  torch::Tensor obs;   // [B, T, obs_dim] float32 (standardised if stats given)
  torch::Tensor act;   // [B, T, act_dim] float32
  torch::Tensor mask;  // [B, T] bool: true on real steps
  torch::Tensor lengths;  // [B] int64: real steps per row (after striding)
  int64_t batch() const { return obs.size(0); }
  int64_t steps() const { return obs.size(1); }
};

// Applies `pre` (keep every time_stride-th step from step 0, cut at
// max_steps) and packs. T is the longest row after that. With `obs_stats`,
// observations are standardised (padding stays zero).
TrajectoryBatch PackTrajectories(
    absl::Span<const TrajectoryView> trajs, int obs_dim, int act_dim,
    const vte::v1::SequencePreprocessing& pre,
    const vte::v1::Standardization* obs_stats = nullptr);

// Number of steps a trajectory of `steps` keeps after `pre`.
int64_t PreprocessedLength(int64_t steps,
                           const vte::v1::SequencePreprocessing& pre);

// Mean over valid steps: x [B, T, F], mask [B, T] -> [B, F].
torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask);

}  // namespace vte

#endif  // VTE_MODELS_TRAJECTORY_BATCH_H_
