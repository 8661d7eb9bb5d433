#include "vte/env/locomotion_env.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace vte {
namespace {

class Locomotion final : public TaskRules {
 public:
  explicit Locomotion(const LocomotionParams& p) : p_(p) {}

  absl::Status CheckModel(const mjModel& m,
                          const EnvSpec& spec) const override {
    if (m.nq - 1 + m.nv != spec.obs_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat("model has nq=", m.nq, " nv=", m.nv,
                       ", task expects obs_dim=", spec.obs_dim, " = nq-1+nv"));
    }
    return absl::OkStatus();
  }

  void ResetState(const mjModel& m, Rng& rng, mjData* d) const override {
    ApplyResetNoise(m, p_.reset_noise, p_.reset_noise_scale, rng, d);
  }

  void WriteObservation(const mjModel& m, const mjData& d,
                        absl::Span<double> out) const override {
    double* o = out.data();
    // qpos without the x position, then qvel
    for (int i = 1; i < m.nq; ++i) *o++ = d.qpos[i];
    for (int i = 0; i < m.nv; ++i) {
      double v = d.qvel[i];
      if (p_.obs_velocity_clip) {
        v = std::clamp(v, -*p_.obs_velocity_clip, *p_.obs_velocity_clip);
      }
      *o++ = v;
    }
  }

  double Reward(const StepContext& step, RewardTerms* info) const override {
    const double x_before = step.qpos_before[0];
    const double x_after = step.after.qpos[0];
    double sum_sq = 0.0;
    for (double a : step.action) sum_sq += a * a;
    info->x_position = x_after;
    info->x_velocity = (x_after - x_before) / step.spec.dt;
    info->forward = p_.forward_reward_weight * info->x_velocity;
    info->ctrl_cost = p_.ctrl_cost_weight * sum_sq;
    info->healthy = p_.healthy_reward;
    return info->forward + info->healthy - info->ctrl_cost;
  }

  bool Terminated(const mjModel& m, const mjData& d) const override {
    return p_.is_healthy != nullptr && !p_.is_healthy(m, d);
  }

 private:
  LocomotionParams p_;
};

}  // namespace

std::shared_ptr<const TaskRules> LocomotionRules(const LocomotionParams& p) {
  return std::make_shared<Locomotion>(p);
}

}  // namespace vte
