// Walker2d-v4: walk forward on two legs without falling.
#include <vector>

#include "vte/env/tasks.h"

namespace vte {
namespace {

bool Walker2dIsHealthy(const mjModel&, const mjData& d) {
  const double z = d.qpos[1];
  const double angle = d.qpos[2];
  return z > 0.8 && z < 2.0 && angle > -1.0 && angle < 1.0;
}

}  // namespace

MujocoTask Walker2dTask() {
  MujocoTask t;
  t.spec = {.id = "Walker2d-v4",
            .obs_dim = 17,
            .act_dim = 6,
            .dt = 0.008,
            .max_episode_steps = 1000,
            // the ctrlrange of every actuator
            .action_low = std::vector<double>(6, -1.0),
            .action_high = std::vector<double>(6, 1.0)};
  t.model_file = "walker2d.xml";
  t.frame_skip = 4;
  LocomotionParams p;
  p.ctrl_cost_weight = 1e-3;
  p.healthy_reward = 1.0;
  p.is_healthy = &Walker2dIsHealthy;
  p.obs_velocity_clip = 10.0;
  p.reset_noise = ResetNoise::kUniform;
  p.reset_noise_scale = 5e-3;
  t.rules = LocomotionRules(p);
  return t;
}

}  // namespace vte
