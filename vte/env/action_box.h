// The action box of an EnvSpec (Gymnasium's action_space): reading it with
// its [-1, 1] default, setting it, and uniform random actions inside it (the
// random policy of SAC's warm-up and of the OOD sets).
#ifndef VTE_ENV_ACTION_BOX_H_
#define VTE_ENV_ACTION_BOX_H_

#include <vector>

#include "vte/env/env.h"
#include "vte/util/random.h"

namespace vte {

// A box of act_dim entries, each [-bound, bound].
inline void SetSymmetricActionBox(EnvSpec* spec, double bound) {
  spec->action_low.assign(spec->act_dim, -bound);
  spec->action_high.assign(spec->act_dim, bound);
}

// Entry i's bounds (-1 and 1 when the spec has no box).
inline double ActionLow(const EnvSpec& spec, int i) {
  return spec.action_low.empty() ? -1.0 : spec.action_low[i];
}
inline double ActionHigh(const EnvSpec& spec, int i) {
  return spec.action_high.empty() ? 1.0 : spec.action_high[i];
}

// Fills `action` (resized to act_dim) uniformly inside the box. For the unit
// box it draws exactly what rng.Uniform(-1, 1) per entry draws.
inline void UniformAction(const EnvSpec& spec, Rng& rng,
                          std::vector<double>* action) {
  action->resize(spec.act_dim);
  for (int i = 0; i < spec.act_dim; ++i)
    (*action)[i] = rng.Uniform(ActionLow(spec, i), ActionHigh(spec, i));
}

}  // namespace vte

#endif  // VTE_ENV_ACTION_BOX_H_
