// A MuJoCo task definition: the model, the frame skip and the time limit
// that every task has, plus the rules that distinguish one task from another
// (initial state, observation, reward, termination).
//
// MujocoEnv (mujoco_env.h) owns the stepping contract common to all tasks:
// action validation, `ctrl = action`, frame_skip x mj_step, then
// mj_rnePostConstraint, truncation at spec.max_episode_steps. The rules only
// read and write the state they are handed.
#ifndef VTE_ENV_MUJOCO_TASK_H_
#define VTE_ENV_MUJOCO_TASK_H_

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "vte/env/env.h"
#include "vte/util/random.h"

namespace vte {

// What a task's reward may read about one control step.
struct StepContext {
  const mjModel& model;
  const EnvSpec& spec;
  absl::Span<const double> action;  // as passed to Step (not clamped)
  absl::Span<const double> qpos_before;
  // The observation the agent acted on (the last one Reset/Step produced).
  absl::Span<const double> observation_before;
  // After frame_skip x mj_step and mj_rnePostConstraint.
  const mjData& after;
};

// The per-task part of an environment. Implementations are immutable and
// thread-safe (one instance is shared by every Env of the task); all state
// lives in the mjData and Rng they are given.
class TaskRules {
 public:
  virtual ~TaskRules() = default;

  // InvalidArgument unless `m` has the shape these rules index into (sizes,
  // named bodies) and `spec` agrees with it. Called once per Env, so the
  // other methods may assume the shape.
  virtual absl::Status CheckModel(const mjModel& m,
                                  const EnvSpec& spec) const = 0;

  // Writes the episode's initial qpos/qvel into `d`, which mj_resetData has
  // just reset; the env calls mj_forward afterwards.
  virtual void ResetState(const mjModel& m, Rng& rng, mjData* d) const = 0;

  // Writes the observation (spec.obs_dim entries) of the current data.
  virtual void WriteObservation(const mjModel& m, const mjData& d,
                                absl::Span<double> out) const = 0;

  // The reward of one control step, with its terms in `*info`.
  virtual double Reward(const StepContext& step, RewardTerms* info) const = 0;

  // True when `d` ends the MDP (e.g. the body fell over).
  virtual bool Terminated(const mjModel& m, const mjData& d) const = 0;
};

struct MujocoTask {
  EnvSpec spec;
  std::string model_file;  // a shipped MJCF file, e.g. "hopper.xml"
  int frame_skip = 1;
  std::shared_ptr<const TaskRules> rules;  // never null in a registered task
};

}  // namespace vte

#endif  // VTE_ENV_MUJOCO_TASK_H_
