#include "vte/env/tasks.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace vte {

std::vector<std::string> EnvIds() {
  return {"Hopper-v4", "Walker2d-v4", "HalfCheetah-v4"};
}

absl::StatusOr<std::string> CanonicalEnvId(absl::string_view name) {
  const std::string lower = absl::AsciiStrToLower(name);
  for (const std::string& id : EnvIds()) {
    const std::string id_lower = absl::AsciiStrToLower(id);
    const std::string alias = id_lower.substr(0, id_lower.find('-'));
    if (lower == id_lower || lower == alias) return id;
  }
  if (lower == "half_cheetah" || lower == "cheetah")
    return std::string("HalfCheetah-v4");
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown environment '", name, "'; known: ",
      absl::StrJoin(EnvIds(), ", "), " (or hopper, walker2d, halfcheetah)"));
}

absl::StatusOr<LocomotionTask> TaskFor(absl::string_view name) {
  auto id = CanonicalEnvId(name);
  if (!id.ok()) return id.status();
  if (*id == "Hopper-v4") return HopperTask();
  if (*id == "Walker2d-v4") return Walker2dTask();
  return HalfCheetahTask();
}

absl::StatusOr<std::unique_ptr<LocomotionEnv>> MakeEnv(absl::string_view name) {
  auto task = TaskFor(name);
  if (!task.ok()) return task.status();
  auto model = SharedEmbeddedModel(task->model_file);
  if (!model.ok()) return model.status();
  return LocomotionEnv::Create(*task, *std::move(model));
}

}  // namespace vte
