// Pusher-v4: a 7-joint arm pushes a cylinder onto a goal on a table; never
// terminates, 100 steps per episode.
#include <cmath>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"

namespace vte {
namespace {

// Indices in pusher.xml, checked against the names in CheckModel.
constexpr int kTipsArmBody = 10;
constexpr int kObjectBody = 11;
constexpr int kGoalBody = 12;
constexpr int kArmJoints = 7;     // qpos/qvel [0, 7): the arm hinges
constexpr int kObjectSlideY = 7;  // then obj_slidey, obj_slidex,
constexpr int kGoalSlideY = 9;    // goal_slidey, goal_slidex
// Where the observation keeps the three body positions.
constexpr int kTipsArmObs = 2 * kArmJoints;
constexpr int kObjectObs = kTipsArmObs + 3;
constexpr int kGoalObs = kObjectObs + 3;

double Distance3(const double* a, const double* b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

class Pusher final : public TaskRules {
 public:
  absl::Status CheckModel(const mjModel& m,
                          const EnvSpec& spec) const override {
    if (m.nq != 11 || m.nv != 11 || spec.obs_dim != 2 * kArmJoints + 9) {
      return absl::InvalidArgumentError(absl::StrCat(
          "model has nq=", m.nq, " nv=", m.nv, ", obs_dim=", spec.obs_dim,
          "; the Pusher needs 11, 11, 23"));
    }
    const std::pair<const char*, int> bodies[] = {{"tips_arm", kTipsArmBody},
                                                  {"object", kObjectBody},
                                                  {"goal", kGoalBody}};
    for (const auto& [name, index] : bodies) {
      if (mj_name2id(&m, mjOBJ_BODY, name) != index) {
        return absl::InvalidArgumentError(
            absl::StrCat("body '", name, "' is not body ", index));
      }
    }
    const std::pair<const char*, int> slides[] = {
        {"obj_slidey", kObjectSlideY},
        {"obj_slidex", kObjectSlideY + 1},
        {"goal_slidey", kGoalSlideY},
        {"goal_slidex", kGoalSlideY + 1}};
    for (const auto& [name, address] : slides) {
      const int j = mj_name2id(&m, mjOBJ_JOINT, name);
      if (j < 0 || m.jnt_qposadr[j] != address || m.jnt_dofadr[j] != address) {
        return absl::InvalidArgumentError(absl::StrCat(
            "joint '", name, "' is not at qpos and qvel index ", address));
      }
    }
    return absl::OkStatus();
  }

  void ResetState(const mjModel& m, Rng& rng, mjData* d) const override {
    for (int i = 0; i < m.nq; ++i) d->qpos[i] = m.qpos0[i];
    // the cylinder's offset: c[0] along y first, redrawn until |c| > 0.17
    double c0 = 0.0, c1 = 0.0;
    do {
      c0 = rng.Uniform(-0.3, 0.0);
      c1 = rng.Uniform(-0.2, 0.2);
    } while (!(std::sqrt(c0 * c0 + c1 * c1) > 0.17));
    d->qpos[kObjectSlideY] = c0;
    d->qpos[kObjectSlideY + 1] = c1;
    d->qpos[kGoalSlideY] = 0.0;
    d->qpos[kGoalSlideY + 1] = 0.0;
    // noise on every dof is drawn, then the object's and goal's is zeroed
    for (int i = 0; i < m.nv; ++i) d->qvel[i] = rng.Uniform(-0.005, 0.005);
    for (int i = kObjectSlideY; i < m.nv; ++i) d->qvel[i] = 0.0;
  }

  void WriteObservation(const mjModel&, const mjData& d,
                        absl::Span<double> out) const override {
    double* o = out.data();
    for (int i = 0; i < kArmJoints; ++i) *o++ = d.qpos[i];
    for (int i = 0; i < kArmJoints; ++i) *o++ = d.qvel[i];
    // body frame origins (Gymnasium's get_body_com), as the last substep
    // computed them
    for (int body : {kTipsArmBody, kObjectBody, kGoalBody}) {
      for (int k = 0; k < 3; ++k) *o++ = d.xpos[3 * body + k];
    }
  }

  double Reward(const StepContext& step, RewardTerms* info) const override {
    // from the positions the agent acted on, i.e. before the physics step
    const double* obs = step.observation_before.data();
    const double reward_near = -Distance3(obs + kObjectObs, obs + kTipsArmObs);
    const double reward_dist = -Distance3(obs + kObjectObs, obs + kGoalObs);
    double sum_sq = 0.0;
    for (double a : step.action) sum_sq += a * a;
    const double reward_ctrl = -sum_sq;
    info->reward_dist = reward_dist;
    info->reward_near = reward_near;
    info->ctrl_cost = 0.1 * sum_sq;
    return reward_dist + 0.1 * reward_ctrl + 0.5 * reward_near;
  }

  bool Terminated(const mjModel&, const mjData&) const override {
    return false;
  }
};

}  // namespace

MujocoTask PusherTask() {
  MujocoTask t;
  t.spec = {.id = "Pusher-v4",
            .obs_dim = 23,
            .act_dim = 7,
            .dt = 0.05,
            .max_episode_steps = 100,
            // the ctrlrange of every actuator
            .action_low = std::vector<double>(7, -2.0),
            .action_high = std::vector<double>(7, 2.0)};
  t.model_file = "pusher.xml";
  t.frame_skip = 5;
  t.rules = std::make_shared<Pusher>();
  return t;
}

}  // namespace vte
