// The shipped tasks and the registry that makes them by id.
#ifndef VTE_ENV_TASKS_H_
#define VTE_ENV_TASKS_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/env/env.h"
#include "vte/env/locomotion_env.h"
#include "vte/env/mujoco_env.h"
#include "vte/env/mujoco_task.h"

namespace vte {

// Gymnasium v4 task definitions (see hopper.cc, walker2d.cc, half_cheetah.cc,
// pusher.cc, humanoid_standup.cc).
MujocoTask HopperTask();
MujocoTask Walker2dTask();
MujocoTask HalfCheetahTask();
MujocoTask PusherTask();
MujocoTask HumanoidStandupTask();

// The canonical ids: "Hopper-v4", "Walker2d-v4", "HalfCheetah-v4",
// "Pusher-v4", "HumanoidStandup-v4".
std::vector<std::string> EnvIds();

// Maps an id or a short alias ("hopper", "walker2d", "halfcheetah", "pusher",
// "humanoidstandup", case-insensitive) to the canonical id, or
// InvalidArgument listing the ids.
absl::StatusOr<std::string> CanonicalEnvId(absl::string_view name);

// The task id a dataset or a representation config names: a registered
// task's canonical id (as CanonicalEnvId), or "custom/<name>" verbatim for
// data without a simulator (the pipeline trains and serves it; rollouts
// need a registered task). InvalidArgument naming both forms otherwise.
absl::StatusOr<std::string> DatasetTaskId(absl::string_view name);

// Whether `id` is a custom/<name> task (no simulator).
bool IsCustomTask(absl::string_view id);

// The short alias of a canonical id: "Hopper-v4" -> "hopper",
// "HumanoidStandup-v4" -> "humanoidstandup" (the id lower-cased up to its
// version). Names default files (data/<alias>.h5, models/<alias>) and configs
// (configs/sac_<alias>.pbtxt). Also defined for unregistered ids
// ("custom/arm-v1" -> "custom/arm").
std::string ShortEnvName(absl::string_view id);

// The task for an id or alias.
absl::StatusOr<MujocoTask> TaskFor(absl::string_view name);

// A new environment instance (sharing the compiled model per process).
absl::StatusOr<std::unique_ptr<MujocoEnv>> MakeEnv(absl::string_view name);

}  // namespace vte

#endif  // VTE_ENV_TASKS_H_
