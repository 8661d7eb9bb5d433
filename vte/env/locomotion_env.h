// The MuJoCo planar locomotion family (Hopper, Walker2d, HalfCheetah) with
// Gymnasium v4 semantics: frame skip, observation layout and clipping, reward
// terms, health-based termination, truncation at the time limit, seeded reset
// noise, mj_rnePostConstraint after stepping.
#ifndef VTE_ENV_LOCOMOTION_ENV_H_
#define VTE_ENV_LOCOMOTION_ENV_H_

#include <optional>
#include <string>
#include <vector>

#include "vte/env/env.h"
#include "vte/env/mujoco_model.h"
#include "vte/util/random.h"

namespace vte {

// Everything that distinguishes one task of the family from another.
struct LocomotionTask {
  EnvSpec spec;
  std::string model_file;  // a shipped MJCF file, e.g. "hopper.xml"
  int frame_skip = 1;
  double forward_reward_weight = 1.0;
  double ctrl_cost_weight = 0.0;
  double healthy_reward = 0.0;  // paid every step, including the last
  // Returns true while the body is healthy; nullptr = never terminates.
  bool (*is_healthy)(const mjModel& m, const mjData& d) = nullptr;
  // Velocities in the observation are clipped to [-clip, clip] when set.
  std::optional<double> obs_velocity_clip;
  enum class ResetNoise {
    kUniform,        // qpos, qvel += U(-scale, scale)
    kUniformNormal,  // qpos += U(-scale, scale), qvel += scale * N(0, 1)
  };
  ResetNoise reset_noise = ResetNoise::kUniform;
  double reset_noise_scale = 0.0;
};

class LocomotionEnv final : public Env {
  struct Key {
    explicit Key() = default;
  };

 public:
  // `model` must be compiled from task.model_file (checked on dims).
  static absl::StatusOr<std::unique_ptr<LocomotionEnv>> Create(
      const LocomotionTask& task, SharedMjModel model);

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
  // warm start.
  struct SimState {
    std::vector<double> qpos, qvel, act, qacc_warmstart, ctrl;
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
  LocomotionEnv(Key, const LocomotionTask& task, SharedMjModel model);

 private:
  void WriteObservation();
  int CountWarnings() const;

  LocomotionTask task_;
  SharedMjModel model_;
  MjDataPtr data_;
  std::vector<double> obs_;
  Rng rng_;
  int elapsed_steps_ = 0;
  bool episode_open_ = false;
  int physics_warnings_ = 0;
};

}  // namespace vte

#endif  // VTE_ENV_LOCOMOTION_ENV_H_
