#include "vte/env/reset_noise.h"

namespace vte {

void ApplyResetNoise(const mjModel& m, ResetNoise noise, double scale, Rng& rng,
                     mjData* d) {
  // the initial state is qpos0 and zero velocity
  for (int i = 0; i < m.nq; ++i)
    d->qpos[i] = m.qpos0[i] + rng.Uniform(-scale, scale);
  for (int i = 0; i < m.nv; ++i) {
    d->qvel[i] = noise == ResetNoise::kUniform ? rng.Uniform(-scale, scale)
                                               : scale * rng.Normal();
  }
}

}  // namespace vte
