#include "vte/env/perturbed_env.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"

namespace vte {

absl::StatusOr<std::unique_ptr<MujocoEnv>> MakePerturbedEnv(
    absl::string_view name, const EnvPerturbation& p) {
  if (!(p.body_mass_scale > 0) || !std::isfinite(p.body_mass_scale)) {
    return absl::InvalidArgumentError(
        absl::StrCat("body_mass_scale: ", p.body_mass_scale,
                     ", must be positive and finite"));
  }
  auto task = TaskFor(name);
  if (!task.ok()) return task.status();
  auto shared = SharedEmbeddedModel(task->model_file);
  if (!shared.ok()) return shared.status();
  MjModelPtr model(mj_copyModel(nullptr, shared->get()));
  if (model == nullptr) {
    return absl::ResourceExhaustedError("mj_copyModel failed");
  }
  for (int b = 0; b < model->nbody; ++b) {
    model->body_mass[b] *= p.body_mass_scale;
    for (int i = 0; i < 3; ++i)
      model->body_inertia[3 * b + i] *= p.body_mass_scale;
  }
  MjDataPtr data(mj_makeData(model.get()));
  mj_setConst(model.get(), data.get());
  return MujocoEnv::Create(*task, SharedMjModel(std::move(model)));
}

}  // namespace vte
