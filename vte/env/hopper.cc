// Hopper-v4: hop forward on one leg without falling.
#include <cmath>
#include <vector>

#include "vte/env/tasks.h"

namespace vte {
namespace {

bool HopperIsHealthy(const mjModel& m, const mjData& d) {
  const double z = d.qpos[1];
  const double angle = d.qpos[2];
  // state_vector()[2:] = (qpos[2:], qvel), all strictly inside (-100, 100)
  for (int i = 2; i < m.nq; ++i) {
    if (!(std::abs(d.qpos[i]) < 100.0)) return false;
  }
  for (int i = 0; i < m.nv; ++i) {
    if (!(std::abs(d.qvel[i]) < 100.0)) return false;
  }
  return z > 0.7 && angle > -0.2 && angle < 0.2;
}

}  // namespace

MujocoTask HopperTask() {
  MujocoTask t;
  t.spec = {.id = "Hopper-v4",
            .obs_dim = 11,
            .act_dim = 3,
            .dt = 0.008,
            .max_episode_steps = 1000,
            // the ctrlrange of every actuator
            .action_low = std::vector<double>(3, -1.0),
            .action_high = std::vector<double>(3, 1.0)};
  t.model_file = "hopper.xml";
  t.frame_skip = 4;
  LocomotionParams p;
  p.ctrl_cost_weight = 1e-3;
  p.healthy_reward = 1.0;
  p.is_healthy = &HopperIsHealthy;
  p.obs_velocity_clip = 10.0;
  p.reset_noise = ResetNoise::kUniform;
  p.reset_noise_scale = 5e-3;
  t.rules = LocomotionRules(p);
  return t;
}

}  // namespace vte
