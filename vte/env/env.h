// The environment interface: Gymnasium's reset/step contract in C++.
//
// An Env owns one simulation instance. It is not thread-safe; give each thread
// its own Env (they may share one compiled model, see mujoco_model.h).
#ifndef VTE_ENV_ENV_H_
#define VTE_ENV_ENV_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace vte {

// Static facts about an environment.
struct EnvSpec {
  std::string id;  // e.g. "Hopper-v4"
  int obs_dim = 0;
  int act_dim = 0;
  double dt = 0.0;            // seconds of simulated time per Step
  int max_episode_steps = 0;  // truncation limit
  // Gymnasium's action_space: the box [action_low, action_high] (each of
  // size act_dim; the actuators' ctrlrange for the MuJoCo tasks). Empty means
  // [-1, 1] in every entry (action_box.h reads it). Policies act in this
  // box: their squashed output is mapped onto it
  // (nn/squashed_gaussian_actor.h).
  std::vector<double> action_low, action_high;
};

// The reward split into its terms, as Gymnasium's `info` reports them. A
// term a task does not have stays 0.
struct RewardTerms {
  double forward = 0.0;    // forward_reward_weight * x_velocity
  double ctrl_cost = 0.0;  // the weighted control cost, subtracted
  double healthy = 0.0;    // the constant paid every step: healthy_reward (0
                           // for HalfCheetah and Pusher), HumanoidStandup's +1
  double x_position = 0.0;
  double x_velocity = 0.0;
  // Pusher, unweighted (reward = dist - ctrl_cost + 0.5 * near)
  double reward_dist = 0.0;  // -|p_object - p_goal|
  double reward_near = 0.0;  // -|p_object - p_tips_arm|
  // HumanoidStandup (reward = linup - ctrl_cost + impact + healthy)
  double reward_linup = 0.0;   // torso height / model timestep
  double reward_impact = 0.0;  // -min(0.5e-6 * sum(cfrc_ext^2), 10)
};

// What Step returns besides the new observation.
struct StepResult {
  double reward = 0.0;
  bool terminated = false;  // the MDP ended (unhealthy); do not bootstrap
  bool truncated = false;   // the time limit was hit; bootstrap through it
  RewardTerms info;
};

class Env {
 public:
  virtual ~Env() = default;

  virtual const EnvSpec& spec() const = 0;

  // Starts a new episode. With a seed, re-seeds the instance's generator
  // first (as Gymnasium's reset(seed=...)); without, continues it.
  virtual void Reset(std::optional<uint64_t> seed = std::nullopt) = 0;

  // Applies `action` (size act_dim, finite) for one control step. Returns
  // InvalidArgument for a wrong size or a non-finite entry, and
  // FailedPrecondition when called before Reset or after the episode ended;
  // the simulation state is unchanged on error.
  virtual absl::StatusOr<StepResult> Step(absl::Span<const double> action) = 0;

  // The current observation (size obs_dim), valid until the next Reset/Step.
  virtual absl::Span<const double> observation() const = 0;

  // Control steps taken in the current episode.
  virtual int elapsed_steps() const = 0;
};

}  // namespace vte

#endif  // VTE_ENV_ENV_H_
