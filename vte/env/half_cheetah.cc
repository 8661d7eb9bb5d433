// HalfCheetah-v4: run forward as fast as possible; never terminates.
#include "vte/env/tasks.h"

namespace vte {

LocomotionTask HalfCheetahTask() {
  LocomotionTask t;
  t.spec = {.id = "HalfCheetah-v4",
            .obs_dim = 17,
            .act_dim = 6,
            .dt = 0.05,
            .max_episode_steps = 1000};
  t.model_file = "half_cheetah.xml";
  t.frame_skip = 5;
  t.ctrl_cost_weight = 0.1;
  t.healthy_reward = 0.0;
  t.is_healthy = nullptr;
  t.obs_velocity_clip = std::nullopt;
  t.reset_noise = LocomotionTask::ResetNoise::kUniformNormal;
  t.reset_noise_scale = 0.1;
  return t;
}

}  // namespace vte
