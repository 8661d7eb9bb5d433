#include "vte/env/tasks.h"

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace vte {
namespace {

struct Registered {
  const char* id;
  MujocoTask (*make)();
};

constexpr Registered kTasks[] = {
    {"Hopper-v4", &HopperTask},
    {"Walker2d-v4", &Walker2dTask},
    {"HalfCheetah-v4", &HalfCheetahTask},
    {"Pusher-v4", &PusherTask},
    {"HumanoidStandup-v4", &HumanoidStandupTask},
};

}  // namespace

std::vector<std::string> EnvIds() {
  std::vector<std::string> ids;
  for (const Registered& t : kTasks) ids.emplace_back(t.id);
  return ids;
}

std::string ShortEnvName(absl::string_view id) {
  const std::string lower = absl::AsciiStrToLower(id);
  const size_t version = lower.rfind("-v");
  return version == std::string::npos ? lower : lower.substr(0, version);
}

absl::StatusOr<std::string> CanonicalEnvId(absl::string_view name) {
  const std::string lower = absl::AsciiStrToLower(name);
  for (const std::string& id : EnvIds()) {
    if (lower == absl::AsciiStrToLower(id) || lower == ShortEnvName(id))
      return id;
  }
  if (lower == "half_cheetah" || lower == "cheetah")
    return std::string("HalfCheetah-v4");
  return absl::InvalidArgumentError(
      absl::StrCat("unknown environment '", name,
                   "'; known: ", absl::StrJoin(EnvIds(), ", "),
                   " (or hopper, walker2d, halfcheetah, pusher, "
                   "humanoidstandup)"));
}

bool IsCustomTask(absl::string_view id) {
  return absl::StartsWith(id, "custom/") && id.size() > 7;
}

absl::StatusOr<std::string> DatasetTaskId(absl::string_view name) {
  if (IsCustomTask(name)) return std::string(name);
  auto id = CanonicalEnvId(name);
  if (id.ok()) return id;
  return absl::InvalidArgumentError(
      absl::StrCat(id.status().message(),
                   ", or custom/<name> for data without a simulator"));
}

absl::StatusOr<MujocoTask> TaskFor(absl::string_view name) {
  auto id = CanonicalEnvId(name);
  if (!id.ok()) return id.status();
  for (const Registered& t : kTasks) {
    if (*id == t.id) return t.make();
  }
  return absl::InternalError(absl::StrCat("no task registered for ", *id));
}

absl::StatusOr<std::unique_ptr<MujocoEnv>> MakeEnv(absl::string_view name) {
  auto task = TaskFor(name);
  if (!task.ok()) return task.status();
  auto model = SharedEmbeddedModel(task->model_file);
  if (!model.ok()) return model.status();
  return MujocoEnv::Create(*task, *std::move(model));
}

}  // namespace vte
