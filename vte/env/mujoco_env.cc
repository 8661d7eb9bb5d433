#include "vte/env/mujoco_env.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace vte {
namespace {

// The spec's action box must be the actuators' ctrlrange, which is where
// MuJoCo clamps ctrl.
absl::Status CheckActionBox(const mjModel& m, const EnvSpec& spec) {
  if (spec.action_low.empty() && spec.action_high.empty())
    return absl::OkStatus();
  if (static_cast<int>(spec.action_low.size()) != m.nu ||
      static_cast<int>(spec.action_high.size()) != m.nu) {
    return absl::InvalidArgumentError(absl::StrCat(
        spec.id, ": the action box has ", spec.action_low.size(), " and ",
        spec.action_high.size(), " bounds, the model ", m.nu, " actuators"));
  }
  for (int i = 0; i < m.nu; ++i) {
    const double lo =
        m.actuator_ctrllimited[i] ? m.actuator_ctrlrange[2 * i] : -1.0;
    const double hi =
        m.actuator_ctrllimited[i] ? m.actuator_ctrlrange[2 * i + 1] : 1.0;
    if (spec.action_low[i] != lo || spec.action_high[i] != hi) {
      return absl::InvalidArgumentError(absl::StrCat(
          spec.id, ": action box entry ", i, " is [", spec.action_low[i], ", ",
          spec.action_high[i], "] but actuator ", i, "'s ctrlrange is [", lo,
          ", ", hi, "]"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<MujocoEnv>> MujocoEnv::Create(
    const MujocoTask& task, SharedMjModel model) {
  if (model == nullptr) return absl::InvalidArgumentError("model is null");
  if (task.rules == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat(task.spec.id, ": the task has no rules"));
  }
  if (task.frame_skip < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        task.spec.id, ": frame_skip must be positive, got ", task.frame_skip));
  }
  if (model->nu != task.spec.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(task.spec.id, ": model has nu=", model->nu,
                     ", task expects act_dim=", task.spec.act_dim));
  }
  if (absl::Status s = CheckActionBox(*model, task.spec); !s.ok()) return s;
  if (absl::Status s = task.rules->CheckModel(*model, task.spec); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(task.spec.id, ": ", s.message()));
  }
  return std::make_unique<MujocoEnv>(Key(), task, std::move(model));
}

MujocoEnv::MujocoEnv(Key, const MujocoTask& task, SharedMjModel model)
    : task_(task),
      model_(std::move(model)),
      data_(mj_makeData(model_.get())),
      obs_(task.spec.obs_dim, 0.0),
      qpos_before_(model_->nq, 0.0) {
  WriteObservation();
}

void MujocoEnv::Reset(std::optional<uint64_t> seed) {
  if (seed.has_value()) rng_.Seed(*seed);
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  task_.rules->ResetState(*m, rng_, d);
  mj_forward(m, d);
  elapsed_steps_ = 0;
  episode_open_ = true;
  physics_warnings_ += CountWarnings();
  WriteObservation();
}

absl::StatusOr<StepResult> MujocoEnv::Step(absl::Span<const double> action) {
  if (!episode_open_) {
    return absl::FailedPreconditionError(absl::StrCat(
        task_.spec.id, ": Step called ",
        elapsed_steps_ == 0 ? "before Reset" : "after the episode ended"));
  }
  if (static_cast<int>(action.size()) != task_.spec.act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat(task_.spec.id, ": action has ", action.size(),
                     " entries, expected ", task_.spec.act_dim));
  }
  for (size_t i = 0; i < action.size(); ++i) {
    if (!std::isfinite(action[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          task_.spec.id, ": action[", i, "] is not finite (", action[i], ")"));
    }
  }

  const mjModel* m = model_.get();
  mjData* d = data_.get();
  std::copy(d->qpos, d->qpos + m->nq, qpos_before_.begin());
  // MuJoCo clamps ctrl to the actuators' ctrlrange internally; d->ctrl and
  // the rules keep the raw action
  std::copy(action.begin(), action.end(), d->ctrl);
  const int warnings_before = CountWarnings();
  for (int i = 0; i < task_.frame_skip; ++i) mj_step(m, d);
  mj_rnePostConstraint(m, d);
  physics_warnings_ += CountWarnings() - warnings_before;

  StepResult r;
  // obs_ still holds the observation the action was chosen on
  const StepContext step{*m, task_.spec, action, qpos_before_, obs_, *d};
  r.reward = task_.rules->Reward(step, &r.info);
  r.terminated = task_.rules->Terminated(*m, *d);
  ++elapsed_steps_;
  r.truncated = elapsed_steps_ >= task_.spec.max_episode_steps;
  if (r.terminated || r.truncated) episode_open_ = false;
  WriteObservation();
  return r;
}

absl::Status MujocoEnv::SetState(absl::Span<const double> qpos,
                                 absl::Span<const double> qvel) {
  if (static_cast<int>(qpos.size()) != model_->nq ||
      static_cast<int>(qvel.size()) != model_->nv) {
    return absl::InvalidArgumentError(absl::StrCat(
        task_.spec.id, ": SetState needs qpos of ", model_->nq, " and qvel of ",
        model_->nv, ", got ", qpos.size(), " and ", qvel.size()));
  }
  std::copy(qpos.begin(), qpos.end(), data_->qpos);
  std::copy(qvel.begin(), qvel.end(), data_->qvel);
  mj_forward(model_.get(), data_.get());
  WriteObservation();
  return absl::OkStatus();
}

MujocoEnv::SimState MujocoEnv::GetSimState() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  SimState s;
  s.qpos.assign(d->qpos, d->qpos + m->nq);
  s.qvel.assign(d->qvel, d->qvel + m->nv);
  s.act.assign(d->act, d->act + m->na);
  s.qacc_warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s.ctrl.assign(d->ctrl, d->ctrl + m->nu);
  s.observation = obs_;
  s.time = d->time;
  s.elapsed_steps = elapsed_steps_;
  s.episode_open = episode_open_;
  s.rng = rng_.state();
  return s;
}

absl::Status MujocoEnv::SetSimState(const SimState& s) {
  const mjModel* m = model_.get();
  if (static_cast<int>(s.qpos.size()) != m->nq ||
      static_cast<int>(s.qvel.size()) != m->nv ||
      static_cast<int>(s.act.size()) != m->na ||
      static_cast<int>(s.qacc_warmstart.size()) != m->nv ||
      static_cast<int>(s.ctrl.size()) != m->nu ||
      (!s.observation.empty() &&
       static_cast<int>(s.observation.size()) != task_.spec.obs_dim)) {
    return absl::InvalidArgumentError(
        absl::StrCat(task_.spec.id, ": simulation state has the wrong sizes"));
  }
  mjData* d = data_.get();
  mj_resetData(m, d);
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qvel.begin(), s.qvel.end(), d->qvel);
  std::copy(s.act.begin(), s.act.end(), d->act);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(),
            d->qacc_warmstart);
  std::copy(s.ctrl.begin(), s.ctrl.end(), d->ctrl);
  d->time = s.time;
  mj_forward(m, d);
  // mj_forward rescales quaternions in qpos and saves its own solution as
  // the next warm start; the next mj_step must see the captured values
  std::copy(s.qpos.begin(), s.qpos.end(), d->qpos);
  std::copy(s.qacc_warmstart.begin(), s.qacc_warmstart.end(),
            d->qacc_warmstart);
  elapsed_steps_ = s.elapsed_steps;
  episode_open_ = s.episode_open;
  rng_.set_state(s.rng);
  if (s.observation.empty()) {
    WriteObservation();
  } else {
    obs_ = s.observation;
  }
  return absl::OkStatus();
}

void MujocoEnv::WriteObservation() {
  task_.rules->WriteObservation(*model_, *data_, absl::MakeSpan(obs_));
}

int MujocoEnv::CountWarnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += data_->warning[i].number;
  return n;
}

}  // namespace vte
