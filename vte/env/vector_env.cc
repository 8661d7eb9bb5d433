#include "vte/env/vector_env.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"

namespace vte {

absl::StatusOr<std::unique_ptr<VectorEnv>> VectorEnv::Create(
    absl::string_view env_id, int num_envs) {
  if (num_envs < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_envs must be positive, got ", num_envs));
  }
  std::vector<std::unique_ptr<MujocoEnv>> envs;
  for (int i = 0; i < num_envs; ++i) {
    auto env = MakeEnv(env_id);
    if (!env.ok()) return env.status();
    envs.push_back(*std::move(env));
  }
  return std::make_unique<VectorEnv>(Key(), std::move(envs));
}

VectorEnv::VectorEnv(Key, std::vector<std::unique_ptr<MujocoEnv>> envs)
    : envs_(std::move(envs)),
      seeds_(envs_.size(), 0),
      obs_(envs_.size() * envs_[0]->spec().obs_dim, 0.0) {}

void VectorEnv::CopyObservation(int slot) {
  auto o = envs_[slot]->observation();
  std::copy(o.begin(), o.end(), obs_.begin() + slot * o.size());
}

void VectorEnv::Reset(uint64_t base_seed) {
  for (int i = 0; i < size(); ++i) {
    seeds_[i] = base_seed + i;
    envs_[i]->Reset(seeds_[i]);
    CopyObservation(i);
  }
  next_seed_ = base_seed + size();
}

absl::Status VectorEnv::Step(absl::Span<const double> actions,
                             std::vector<SlotStep>* out,
                             std::vector<double>* next_obs) {
  const int act_dim = spec().act_dim;
  const int obs_dim = spec().obs_dim;
  if (static_cast<int>(actions.size()) != size() * act_dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("actions has ", actions.size(), " entries, expected ",
                     size() * act_dim));
  }
  out->resize(size());
  if (next_obs != nullptr) next_obs->resize(obs_.size());
  for (int i = 0; i < size(); ++i) {
    auto r = envs_[i]->Step(actions.subspan(i * act_dim, act_dim));
    if (!r.ok()) return r.status();
    SlotStep& s = (*out)[i];
    s.result = *r;
    s.episode_seed = seeds_[i];
    s.episode_ended = r->terminated || r->truncated;
    if (next_obs != nullptr) {
      auto o = envs_[i]->observation();
      std::copy(o.begin(), o.end(), next_obs->begin() + i * obs_dim);
    }
    if (s.episode_ended) {
      seeds_[i] = next_seed_++;
      envs_[i]->Reset(seeds_[i]);
    }
    CopyObservation(i);
  }
  return absl::OkStatus();
}

}  // namespace vte
