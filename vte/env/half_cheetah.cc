// HalfCheetah-v4: run forward as fast as possible; never terminates.
#include <vector>

#include "vte/env/tasks.h"

namespace vte {

MujocoTask HalfCheetahTask() {
  MujocoTask t;
  t.spec = {.id = "HalfCheetah-v4",
            .obs_dim = 17,
            .act_dim = 6,
            .dt = 0.05,
            .max_episode_steps = 1000,
            // the ctrlrange of every actuator
            .action_low = std::vector<double>(6, -1.0),
            .action_high = std::vector<double>(6, 1.0)};
  t.model_file = "half_cheetah.xml";
  t.frame_skip = 5;
  LocomotionParams p;
  p.ctrl_cost_weight = 0.1;
  p.healthy_reward = 0.0;
  p.is_healthy = nullptr;
  p.obs_velocity_clip = std::nullopt;
  p.reset_noise = ResetNoise::kUniformNormal;
  p.reset_noise_scale = 0.1;
  t.rules = LocomotionRules(p);
  return t;
}

}  // namespace vte
