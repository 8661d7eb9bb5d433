#include "vte/env/locomotion_env.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace vte {

absl::StatusOr<std::unique_ptr<LocomotionEnv>> LocomotionEnv::Create(
    const LocomotionTask& task, SharedMjModel model) {
  if (model == nullptr) return absl::InvalidArgumentError("model is null");
  if (model->nq - 1 + model->nv != task.spec.obs_dim ||
      model->nu != task.spec.act_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        task.spec.id, ": model has nq=", model->nq, " nv=", model->nv,
        " nu=", model->nu, ", task expects obs_dim=", task.spec.obs_dim,
        " act_dim=", task.spec.act_dim));
  }
  return std::make_unique<LocomotionEnv>(Key(), task, std::move(model));
}

LocomotionEnv::LocomotionEnv(Key, const LocomotionTask& task,
                             SharedMjModel model)
    : task_(task),
      model_(std::move(model)),
      data_(mj_makeData(model_.get())),
      obs_(task.spec.obs_dim, 0.0) {
  WriteObservation();
}

void LocomotionEnv::Reset(std::optional<uint64_t> seed) {
  if (seed.has_value()) rng_.Seed(*seed);
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  const double scale = task_.reset_noise_scale;
  // the initial state is qpos0 (what mj_resetData set) and zero velocity
  for (int i = 0; i < m->nq; ++i)
    d->qpos[i] = m->qpos0[i] + rng_.Uniform(-scale, scale);
  for (int i = 0; i < m->nv; ++i) {
    d->qvel[i] = task_.reset_noise == LocomotionTask::ResetNoise::kUniform
                     ? rng_.Uniform(-scale, scale)
                     : scale * rng_.Normal();
  }
  mj_forward(m, d);
  elapsed_steps_ = 0;
  episode_open_ = true;
  physics_warnings_ += CountWarnings();
  WriteObservation();
}

absl::StatusOr<StepResult> LocomotionEnv::Step(
    absl::Span<const double> action) {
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
  const double x_before = d->qpos[0];
  // MuJoCo clamps ctrl to the actuators' ctrlrange; the cost uses the raw
  // action
  std::copy(action.begin(), action.end(), d->ctrl);
  const int warnings_before = CountWarnings();
  for (int i = 0; i < task_.frame_skip; ++i) mj_step(m, d);
  mj_rnePostConstraint(m, d);
  physics_warnings_ += CountWarnings() - warnings_before;
  const double x_after = d->qpos[0];

  StepResult r;
  double sum_sq = 0.0;
  for (double a : action) sum_sq += a * a;
  r.info.x_position = x_after;
  r.info.x_velocity = (x_after - x_before) / task_.spec.dt;
  r.info.forward = task_.forward_reward_weight * r.info.x_velocity;
  r.info.ctrl_cost = task_.ctrl_cost_weight * sum_sq;
  r.info.healthy = task_.healthy_reward;
  r.reward = r.info.forward + r.info.healthy - r.info.ctrl_cost;
  r.terminated = task_.is_healthy != nullptr && !task_.is_healthy(*m, *d);
  ++elapsed_steps_;
  r.truncated = elapsed_steps_ >= task_.spec.max_episode_steps;
  if (r.terminated || r.truncated) episode_open_ = false;
  WriteObservation();
  return r;
}

absl::Status LocomotionEnv::SetState(absl::Span<const double> qpos,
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

LocomotionEnv::SimState LocomotionEnv::GetSimState() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  SimState s;
  s.qpos.assign(d->qpos, d->qpos + m->nq);
  s.qvel.assign(d->qvel, d->qvel + m->nv);
  s.act.assign(d->act, d->act + m->na);
  s.qacc_warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s.ctrl.assign(d->ctrl, d->ctrl + m->nu);
  s.time = d->time;
  s.elapsed_steps = elapsed_steps_;
  s.episode_open = episode_open_;
  s.rng = rng_.state();
  return s;
}

absl::Status LocomotionEnv::SetSimState(const SimState& s) {
  const mjModel* m = model_.get();
  if (static_cast<int>(s.qpos.size()) != m->nq ||
      static_cast<int>(s.qvel.size()) != m->nv ||
      static_cast<int>(s.act.size()) != m->na ||
      static_cast<int>(s.qacc_warmstart.size()) != m->nv ||
      static_cast<int>(s.ctrl.size()) != m->nu) {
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
  elapsed_steps_ = s.elapsed_steps;
  episode_open_ = s.episode_open;
  rng_.set_state(s.rng);
  WriteObservation();
  return absl::OkStatus();
}

void LocomotionEnv::WriteObservation() {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  double* out = obs_.data();
  // qpos without the x position, then qvel
  for (int i = 1; i < m->nq; ++i) *out++ = d->qpos[i];
  for (int i = 0; i < m->nv; ++i) {
    double v = d->qvel[i];
    if (task_.obs_velocity_clip) {
      v = std::clamp(v, -*task_.obs_velocity_clip, *task_.obs_velocity_clip);
    }
    *out++ = v;
  }
}

int LocomotionEnv::CountWarnings() const {
  int n = 0;
  for (int i = 0; i < mjNWARNING; ++i) n += data_->warning[i].number;
  return n;
}

}  // namespace vte
