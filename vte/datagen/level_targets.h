// Level targets for a task the paper gives no dataset returns for (Pusher,
// HumanoidStandup, a user's own simulator task): the expert is the SAC run's
// steadiest best evaluation, and low / medium sit 1/4 and 1/2 of the way
// from a uniform random policy's return to the expert's. pick-levels then
// chooses actors near these targets as it does near the paper's.
//
// Thread safety: the function is self-contained (its own environments).
#ifndef VTE_DATAGEN_LEVEL_TARGETS_H_
#define VTE_DATAGEN_LEVEL_TARGETS_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct RandomToExpertTargets {
  std::string env_id;
  double random_return = 0;  // mean over the random episodes
  double random_std = 0;
  int64_t expert_step = 0;   // the evaluation row the expert was taken from
  double expert_return = 0;  // its sampled-action mean return
  double expert_std = 0;
  // {"low", R0 + (E - R0) / 4}, {"medium", R0 + (E - R0) / 2},
  // {"expert", E}
  std::vector<std::pair<std::string, double>> targets;
};

// Reads run_dir/config.pbtxt (the SAC config: its env) and run_dir/eval.csv.
// The expert row maximises sampled mean - sampled std - |deterministic mean
// - sampled mean| (high, consistent, and alike under the mean action); the
// random return is measured over `random_episodes` episodes of actions drawn
// uniformly in the action box (seeds from `seed`). InvalidArgument for a
// malformed log or a log without evaluations, NotFound for missing files,
// FailedPrecondition when the expert is not above the random policy.
absl::StatusOr<RandomToExpertTargets> DeriveRandomToExpertTargets(
    const std::string& run_dir, int random_episodes, uint64_t seed);

}  // namespace vte

#endif  // VTE_DATAGEN_LEVEL_TARGETS_H_
