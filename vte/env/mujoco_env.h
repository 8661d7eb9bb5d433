// A MuJoCo task with Gymnasium v4 semantics: `ctrl = action`, frame_skip x
// mj_step, then mj_rnePostConstraint (no mj_forward: the observation shows
// what the last substep computed), truncation at the time limit, one seeded
// generator per instance. What differs between tasks comes from the task's
// rules (mujoco_task.h).
#ifndef VTE_ENV_MUJOCO_ENV_H_
#define VTE_ENV_MUJOCO_ENV_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/env/env.h"
#include "vte/env/mujoco_model.h"
#include "vte/env/mujoco_task.h"
#include "vte/util/random.h"

namespace vte {

class MujocoEnv final : public Env {
  struct Key {
    explicit Key() = default;
  };

 public:
  // `model` must be compiled from task.model_file: InvalidArgument when the
  // task's rules refuse its shape or its nu is not spec.act_dim.
  static absl::StatusOr<std::unique_ptr<MujocoEnv>> Create(
      const MujocoTask& task, SharedMjModel model);

  const EnvSpec& spec() const override { return task_.spec; }
  void Reset(std::optional<uint64_t> seed = std::nullopt) override;
  absl::StatusOr<StepResult> Step(absl::Span<const double> action) override;
  absl::Span<const double> observation() const override { return obs_; }
  int elapsed_steps() const override { return elapsed_steps_; }

  // Read access to the simulation, for tests and diagnostics.
  const mjModel& model() const { return *model_; }
  const mjData& data() const { return *data_; }
  // Writes qpos/qvel directly (then mj_forward), e.g. to test termination.
  absl::Status SetState(absl::Span<const double> qpos,
                        absl::Span<const double> qvel);
  // The full dynamic state, to continue an episode bit-exactly elsewhere
  // (training checkpoints). MuJoCo 2.2 has no mj_getState, so we keep the
  // fields that mj_step reads: time, qpos, qvel, act, ctrl and the solver's
  // warm start, plus the current observation, which for some tasks is not a
  // function of qpos/qvel (Pusher's body positions lag one substep,
  // HumanoidStandup's com-based quantities come from the last Runge-Kutta
  // stage).
  struct SimState {
    std::vector<double> qpos, qvel, act, qacc_warmstart, ctrl;
    // Empty = recompute it from the restored state: exact for the
    // locomotion tasks, whose observation is qpos and qvel.
    std::vector<double> observation;
    double time = 0.0;
    int elapsed_steps = 0;
    bool episode_open = false;
    Rng::State rng{};
  };
  SimState GetSimState() const;
  absl::Status SetSimState(const SimState& s);

  // Number of MuJoCo warnings (instabilities, contact overflows) so far.
  int physics_warnings() const { return physics_warnings_; }

  // Use Create.
  MujocoEnv(Key, const MujocoTask& task, SharedMjModel model);

 private:
  void WriteObservation();
  int CountWarnings() const;

  MujocoTask task_;
  SharedMjModel model_;
  MjDataPtr data_;
  std::vector<double> obs_;
  std::vector<double> qpos_before_;  // scratch for Step
  Rng rng_;
  int elapsed_steps_ = 0;
  bool episode_open_ = false;
  int physics_warnings_ = 0;
};

}  // namespace vte

#endif  // VTE_ENV_MUJOCO_ENV_H_
