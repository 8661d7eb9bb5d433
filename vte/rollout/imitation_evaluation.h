// The imitation metric of the paper (docs/method.md section 5): for each
// held-out demonstration, deterministic episodes of the policy conditioned on
// that demonstration; error = |R_demo - R_episode| / |R_demo|, summarised as
// mean
// +- std over all episodes and per level.
#ifndef VTE_ROLLOUT_IMITATION_EVALUATION_H_
#define VTE_ROLLOUT_IMITATION_EVALUATION_H_

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace vte {

struct Demonstration {
  int episode = 0;  // index in the dataset
  int level = -1;
  double demo_return = 0.0;
  std::vector<float> cond;  // what the policy is conditioned on for it
};

// obs [N, obs_dim] (raw environment observations) and cond [N, cond_dim]
// -> actions [N, act_dim].
using ConditionalPolicy = std::function<torch::Tensor(
    const torch::Tensor& obs, const torch::Tensor& cond)>;

struct ImitationEpisode {
  int demo = 0;  // index into the demonstrations
  uint64_t seed = 0;
  double ret = 0.0;
  int length = 0;
  double error = 0.0;  // relative
};

struct ImitationSummary {
  int episodes = 0;
  double error_mean = 0.0, error_std = 0.0;  // relative (0.01 = 1 %)
  double return_mean = 0.0, return_std = 0.0;
  double demo_return_mean = 0.0;  // over the episodes' demonstrations
};

struct ImitationResult {
  std::vector<Demonstration> demos;
  std::vector<ImitationEpisode> episodes;
  ImitationSummary overall;
  std::vector<ImitationSummary> per_level;  // by level index
};

// `episodes_per_demo` episodes per demonstration, all run together; episode
// j of demonstration d has reset seed base_seed + d * episodes_per_demo + j.
absl::StatusOr<ImitationResult> EvaluateImitation(
    const std::string& env_id, const std::vector<Demonstration>& demos,
    int episodes_per_demo, uint64_t base_seed, int num_levels,
    const ConditionalPolicy& policy);

// One row per episode: demo_episode, level, demo_return, seed, return,
// length, error.
absl::Status WriteImitationCsv(const std::string& path,
                               const ImitationResult& result);

// A markdown table: per level and overall, the demonstrations' mean return,
// the achieved return (mean +- std) and the error in % (mean +- std).
std::string ImitationMarkdown(const ImitationResult& result,
                              const std::vector<std::string>& level_names,
                              const std::string& title);

}  // namespace vte

#endif  // VTE_ROLLOUT_IMITATION_EVALUATION_H_
