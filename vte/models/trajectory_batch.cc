#include "vte/models/trajectory_batch.h"

#include <algorithm>
#include <cstring>

namespace vte {

int64_t PreprocessedLength(int64_t steps,
                           const vte::v1::SequencePreprocessing& pre) {
  if (steps <= 0) return 0;
  const int64_t stride = std::max<int64_t>(1, pre.time_stride());
  int64_t kept =
      (steps + stride - 1) / stride;  // steps 0, stride, 2 stride, ...
  if (pre.max_steps() > 0) kept = std::min<int64_t>(kept, pre.max_steps());
  return kept;
}

TrajectoryBatch PackTrajectories(absl::Span<const TrajectoryView> trajs,
                                 int obs_dim, int act_dim,
                                 const vte::v1::SequencePreprocessing& pre,
                                 const vte::v1::Standardization* obs_stats) {
  const int64_t batch = static_cast<int64_t>(trajs.size());
  const int64_t stride = std::max<int64_t>(1, pre.time_stride());
  std::vector<int64_t> lengths(batch);
  int64_t longest = 0;
  for (int64_t b = 0; b < batch; ++b) {
    // a view shorter than `steps` rows is read only as far as it goes
    const TrajectoryView& t = trajs[b];
    int64_t rows = t.steps;
    if (obs_dim > 0) rows = std::min<int64_t>(rows, t.obs.size() / obs_dim);
    if (act_dim > 0) rows = std::min<int64_t>(rows, t.act.size() / act_dim);
    lengths[b] = PreprocessedLength(rows, pre);
    longest = std::max(longest, lengths[b]);
  }

  // per-dimension scale and shift (identity without statistics)
  std::vector<float> shift(obs_dim, 0.0f), scale(obs_dim, 1.0f);
  if (obs_stats != nullptr && pre.standardize_observations()) {
    for (int i = 0; i < obs_dim; ++i) {
      if (i < obs_stats->mean_size()) shift[i] = obs_stats->mean(i);
      if (i < obs_stats->std_size() && obs_stats->std(i) > 0)
        scale[i] = 1.0f / obs_stats->std(i);
    }
  }

  TrajectoryBatch out;
  out.obs = torch::zeros({batch, longest, obs_dim});
  out.act = torch::zeros({batch, longest, act_dim});
  out.mask = torch::zeros({batch, longest}, torch::kBool);
  out.lengths =
      torch::from_blob(lengths.data(), {batch}, torch::kInt64).clone();
  float* obs = out.obs.data_ptr<float>();
  float* act = out.act.data_ptr<float>();
  bool* mask = out.mask.data_ptr<bool>();
  for (int64_t b = 0; b < batch; ++b) {
    const TrajectoryView& t = trajs[b];
    for (int64_t k = 0; k < lengths[b]; ++k) {
      const int64_t src = k * stride;
      float* o = obs + (b * longest + k) * obs_dim;
      const float* so = t.obs.data() + src * obs_dim;
      for (int i = 0; i < obs_dim; ++i) o[i] = (so[i] - shift[i]) * scale[i];
      std::memcpy(act + (b * longest + k) * act_dim,
                  t.act.data() + src * act_dim, act_dim * sizeof(float));
      mask[b * longest + k] = true;
    }
  }
  return out;
}

torch::Tensor MaskedMean(const torch::Tensor& x, const torch::Tensor& mask) {
  auto m = mask.to(x.scalar_type()).unsqueeze(-1);  // [B, T, 1]
  auto count = m.sum(1).clamp_min(1.0);             // [B, 1]
  return (x * m).sum(1) / count;
}

}  // namespace vte
