// The MuJoCo planar locomotion family (Hopper, Walker2d, HalfCheetah) with
// Gymnasium v4 semantics: observation qpos[1:] then (optionally clipped)
// qvel, reward forward velocity + healthy reward - control cost, health-based
// termination, seeded reset noise.
#ifndef VTE_ENV_LOCOMOTION_ENV_H_
#define VTE_ENV_LOCOMOTION_ENV_H_

#include <memory>
#include <optional>

#include "vte/env/mujoco_env.h"
#include "vte/env/mujoco_task.h"
#include "vte/env/reset_noise.h"

namespace vte {

// Everything that distinguishes one task of the family from another, beyond
// its spec, model and frame skip.
struct LocomotionParams {
  double forward_reward_weight = 1.0;
  double ctrl_cost_weight = 0.0;
  double healthy_reward = 0.0;  // paid every step, including the last
  // Returns true while the body is healthy; nullptr = never terminates.
  bool (*is_healthy)(const mjModel& m, const mjData& d) = nullptr;
  // Velocities in the observation are clipped to [-clip, clip] when set.
  std::optional<double> obs_velocity_clip;
  ResetNoise reset_noise = ResetNoise::kUniform;
  double reset_noise_scale = 0.0;
};

// The rules of a locomotion task. Its models need nq - 1 + nv == obs_dim.
std::shared_ptr<const TaskRules> LocomotionRules(const LocomotionParams& p);

// The names the training, rollout and checkpoint code use for the general
// environment and task types.
using LocomotionEnv = MujocoEnv;
using LocomotionTask = MujocoTask;

}  // namespace vte

#endif  // VTE_ENV_LOCOMOTION_ENV_H_
