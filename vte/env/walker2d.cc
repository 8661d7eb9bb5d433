// Walker2d-v4: walk forward on two legs without falling.
#include "vte/env/tasks.h"

namespace vte {
namespace {

bool Walker2dIsHealthy(const mjModel&, const mjData& d) {
  const double z = d.qpos[1];
  const double angle = d.qpos[2];
  return z > 0.8 && z < 2.0 && angle > -1.0 && angle < 1.0;
}

}  // namespace

LocomotionTask Walker2dTask() {
  LocomotionTask t;
  t.spec = {.id = "Walker2d-v4",
            .obs_dim = 17,
            .act_dim = 6,
            .dt = 0.008,
            .max_episode_steps = 1000};
  t.model_file = "walker2d.xml";
  t.frame_skip = 4;
  t.ctrl_cost_weight = 1e-3;
  t.healthy_reward = 1.0;
  t.is_healthy = &Walker2dIsHealthy;
  t.obs_velocity_clip = 10.0;
  t.reset_noise = LocomotionTask::ResetNoise::kUniform;
  t.reset_noise_scale = 5e-3;
  return t;
}

}  // namespace vte
