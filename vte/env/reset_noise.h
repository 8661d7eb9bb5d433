// Gymnasium's reset noise around the model's initial state: the two variants
// the v4 MuJoCo tasks use.
#ifndef VTE_ENV_RESET_NOISE_H_
#define VTE_ENV_RESET_NOISE_H_

#include <mujoco/mujoco.h>

#include "vte/util/random.h"

namespace vte {

enum class ResetNoise {
  kUniform,        // qpos = qpos0 + U(-scale, scale), qvel = U(-scale, scale)
  kUniformNormal,  // qpos = qpos0 + U(-scale, scale), qvel = scale * N(0, 1)
};

// Overwrites all nq entries of d->qpos, then all nv of d->qvel, drawing
// from `rng` in that order.
void ApplyResetNoise(const mjModel& m, ResetNoise noise, double scale, Rng& rng,
                     mjData* d);

}  // namespace vte

#endif  // VTE_ENV_RESET_NOISE_H_
