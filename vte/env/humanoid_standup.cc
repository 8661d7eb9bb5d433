// HumanoidStandup-v4: a 3-D humanoid lying on the floor is paid for the height
// of its torso; never terminates.
#include <algorithm>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/env/reset_noise.h"
#include "vte/env/tasks.h"

namespace vte {
namespace {

class HumanoidStandup final : public TaskRules {
 public:
  absl::Status CheckModel(const mjModel& m,
                          const EnvSpec& spec) const override {
    if (m.njnt < 1 || m.jnt_type[0] != mjJNT_FREE) {
      return absl::InvalidArgumentError(
          "the first joint must be the torso's free joint");
    }
    const int obs_dim =
        (m.nq - 2) + m.nv + 10 * m.nbody + 6 * m.nbody + m.nv + 6 * m.nbody;
    if (obs_dim != spec.obs_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat("model has nq=", m.nq, " nv=", m.nv, " nbody=", m.nbody,
                       ", task expects obs_dim=", spec.obs_dim,
                       " = nq-2 + nv + 22*nbody + nv"));
    }
    return absl::OkStatus();
  }

  void ResetState(const mjModel& m, Rng& rng, mjData* d) const override {
    // every qpos entry, the quaternion's too; the env's mj_forward then
    // normalises the quaternion in qpos
    ApplyResetNoise(m, ResetNoise::kUniform, 0.01, rng, d);
  }

  void WriteObservation(const mjModel& m, const mjData& d,
                        absl::Span<double> out) const override {
    double* o = out.data();
    // qpos without the torso's x and y, qvel, then the com-based quantities
    // of every body (the world's rows included, always 0 but kept in v4)
    o = std::copy(d.qpos + 2, d.qpos + m.nq, o);
    o = std::copy(d.qvel, d.qvel + m.nv, o);
    o = std::copy(d.cinert, d.cinert + 10 * m.nbody, o);
    o = std::copy(d.cvel, d.cvel + 6 * m.nbody, o);
    o = std::copy(d.qfrc_actuator, d.qfrc_actuator + m.nv, o);
    std::copy(d.cfrc_ext, d.cfrc_ext + 6 * m.nbody, o);
  }

  double Reward(const StepContext& step, RewardTerms* info) const override {
    const mjModel& m = step.model;
    const mjData& d = step.after;
    // the torso's height itself over the model timestep (not dt, and not a
    // velocity), as Gymnasium's v4 computes it
    const double uph = (d.qpos[2] - 0.0) / m.opt.timestep;
    // data.ctrl is the action as passed: the cost is not clipped
    double ctrl_sq = 0.0;
    for (double a : step.action) ctrl_sq += a * a;
    const double quad_ctrl = 0.1 * ctrl_sq;
    double impact_sq = 0.0;
    for (int i = 0; i < 6 * m.nbody; ++i)
      impact_sq += d.cfrc_ext[i] * d.cfrc_ext[i];
    const double quad_impact = std::min(0.5e-6 * impact_sq, 10.0);
    info->reward_linup = uph;
    info->ctrl_cost = quad_ctrl;
    info->reward_impact = -quad_impact;
    info->healthy = 1.0;
    return uph - quad_ctrl - quad_impact + 1.0;
  }

  bool Terminated(const mjModel&, const mjData&) const override {
    return false;
  }
};

}  // namespace

MujocoTask HumanoidStandupTask() {
  MujocoTask t;
  t.spec = {.id = "HumanoidStandup-v4",
            .obs_dim = 376,
            .act_dim = 17,
            .dt = 0.015,
            .max_episode_steps = 1000,
            // the ctrlrange of every actuator
            .action_low = std::vector<double>(17, -0.4),
            .action_high = std::vector<double>(17, 0.4)};
  t.model_file = "humanoidstandup.xml";
  t.frame_skip = 5;
  t.rules = std::make_shared<HumanoidStandup>();
  return t;
}

}  // namespace vte
