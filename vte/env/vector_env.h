// N independent environments stepped together, for data collection and
// evaluation. Each slot resets itself when its episode ends, drawing the next
// episode seed from a seed sequence, so a run is reproducible from one seed.
#ifndef VTE_ENV_VECTOR_ENV_H_
#define VTE_ENV_VECTOR_ENV_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/env/env.h"
#include "vte/env/mujoco_env.h"

namespace vte {

class VectorEnv {
  struct Key {
    explicit Key() = default;
  };

 public:
  static absl::StatusOr<std::unique_ptr<VectorEnv>> Create(
      absl::string_view env_id, int num_envs);

  int size() const { return static_cast<int>(envs_.size()); }
  const EnvSpec& spec() const { return envs_[0]->spec(); }

  // Resets slot i with seed base_seed + i; later episodes of all slots take
  // base_seed + size(), base_seed + size() + 1, ... in the order they start.
  void Reset(uint64_t base_seed);

  // One outcome per slot after Step.
  struct SlotStep {
    StepResult result;
    uint64_t episode_seed;  // the seed of the episode this step belongs to
    bool episode_ended;     // terminated or truncated; the slot was reset
  };

  // `actions` is size() x act_dim, row-major. `next_obs` (if non-null) gets
  // the observation reached by the action, before any automatic reset;
  // observations() then shows the first observation of the new episode.
  absl::Status Step(absl::Span<const double> actions,
                    std::vector<SlotStep>* out,
                    std::vector<double>* next_obs = nullptr);

  // size() x obs_dim, row-major: the current observation of every slot.
  const std::vector<double>& observations() const { return obs_; }
  uint64_t episode_seed(int slot) const { return seeds_[slot]; }
  Env& env(int slot) { return *envs_[slot]; }

  // Use Create.
  VectorEnv(Key, std::vector<std::unique_ptr<MujocoEnv>> envs);

 private:
  void CopyObservation(int slot);

  std::vector<std::unique_ptr<MujocoEnv>> envs_;
  std::vector<uint64_t> seeds_;
  std::vector<double> obs_;
  uint64_t next_seed_ = 0;
};

}  // namespace vte

#endif  // VTE_ENV_VECTOR_ENV_H_
