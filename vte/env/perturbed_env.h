// Environments whose physics differ from the shipped ones, for measuring
// how a model trained on the shipped dynamics reacts to a shift (the
// out-of-distribution evaluation): every body's mass and inertia scaled by
// one factor (the same shapes, denser or lighter material).
#ifndef VTE_ENV_PERTURBED_ENV_H_
#define VTE_ENV_PERTURBED_ENV_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/env/mujoco_env.h"

namespace vte {

struct EnvPerturbation {
  double body_mass_scale = 1.0;  // > 0; 1 = the shipped model
};

// A new instance of task `name` on its own copy of the compiled model with
// the perturbation applied (derived constants recomputed with mj_setConst).
// InvalidArgument for a scale that is not positive and finite.
absl::StatusOr<std::unique_ptr<MujocoEnv>> MakePerturbedEnv(
    absl::string_view name, const EnvPerturbation& perturbation);

}  // namespace vte

#endif  // VTE_ENV_PERTURBED_ENV_H_
