// Runs whole episodes of a policy in a vector of environments, one episode
// per slot, batching the policy's forward pass across slots.
#ifndef VTE_ROLLOUT_POLICY_EVALUATION_H_
#define VTE_ROLLOUT_POLICY_EVALUATION_H_

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct EpisodeStats {
  std::vector<double> returns;
  std::vector<int> lengths;
  // Per episode, averaged over its steps: the forward speed (the x velocity
  // the reward is paid for) and the torso pitch, observation[1] in all three
  // tasks (the rooty joint: 0 upright, positive leaning back), in radians.
  std::vector<double> mean_x_velocity;
  std::vector<double> mean_torso_pitch;
  double mean_return() const;
  double std_return() const;
  double mean_length() const;
};

// obs [N, obs_dim] float32 -> actions [N, act_dim].
using BatchPolicy = std::function<torch::Tensor(const torch::Tensor& obs)>;

// `episodes` episodes with seeds base_seed, base_seed + 1, ...
absl::StatusOr<EpisodeStats> RunEpisodes(const std::string& env_id,
                                         int episodes, uint64_t base_seed,
                                         const BatchPolicy& policy);

}  // namespace vte

#endif  // VTE_ROLLOUT_POLICY_EVALUATION_H_
