// A preallocated ring buffer of transitions (x, a, r, x', terminated),
// optionally with a per-transition conditioning vector (the embedding in
// conditional IQ-Learn). Sampling writes into preallocated batch tensors.
#ifndef VTE_TRAIN_REPLAY_BUFFER_H_
#define VTE_TRAIN_REPLAY_BUFFER_H_

#include <torch/torch.h>

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "vte/util/random.h"

namespace vte {

struct ReplayBatch {
  torch::Tensor obs;         // [B, obs_dim]
  torch::Tensor actions;     // [B, act_dim]
  torch::Tensor rewards;     // [B, 1]
  torch::Tensor next_obs;    // [B, obs_dim]
  torch::Tensor terminated;  // [B, 1], 1 where the MDP ended (no bootstrap)
  torch::Tensor cond;        // [B, cond_dim], undefined when cond_dim == 0
};

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t capacity, int obs_dim, int act_dim, int cond_dim = 0);

  // Adds one transition. A time-limit truncation is stored with
  // terminated = false: its value target still bootstraps.
  void Add(absl::Span<const float> obs, absl::Span<const float> action,
           float reward, absl::Span<const float> next_obs, bool terminated,
           absl::Span<const float> cond = {});

  // Uniform sample with replacement. The returned tensors are views of
  // buffers owned by this object, overwritten by the next Sample.
  const ReplayBatch& Sample(int batch_size, Rng& rng);

  int64_t size() const { return size_; }
  int64_t capacity() const { return capacity_; }

  // Binary snapshot of the filled part (header + arrays).
  absl::Status Save(const std::string& path) const;
  absl::Status Load(const std::string& path);

 private:
  int64_t capacity_;
  int obs_dim_, act_dim_, cond_dim_;
  int64_t size_ = 0;
  int64_t next_ = 0;
  torch::Tensor obs_, actions_, rewards_, next_obs_, terminated_, cond_;
  torch::Tensor index_;
  ReplayBatch batch_;
};

}  // namespace vte

#endif  // VTE_TRAIN_REPLAY_BUFFER_H_
