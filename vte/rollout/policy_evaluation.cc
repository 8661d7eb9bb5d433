#include "vte/rollout/policy_evaluation.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "vte/env/vector_env.h"

namespace vte {

double EpisodeStats::mean_return() const {
  double s = 0;
  for (double r : returns) s += r;
  return returns.empty() ? 0.0 : s / returns.size();
}

double EpisodeStats::std_return() const {
  if (returns.size() < 2) return 0.0;
  const double m = mean_return();
  double s = 0;
  for (double r : returns) s += (r - m) * (r - m);
  return std::sqrt(s / returns.size());
}

double EpisodeStats::mean_length() const {
  double s = 0;
  for (int l : lengths) s += l;
  return lengths.empty() ? 0.0 : s / lengths.size();
}

absl::StatusOr<EpisodeStats> RunEpisodes(const std::string& env_id,
                                         int episodes, uint64_t base_seed,
                                         const BatchPolicy& policy) {
  auto venv_or = VectorEnv::Create(env_id, episodes);
  if (!venv_or.ok()) return venv_or.status();
  VectorEnv& venv = **venv_or;
  const int obs_dim = venv.spec().obs_dim;
  const int act_dim = venv.spec().act_dim;
  venv.Reset(base_seed);

  EpisodeStats stats;
  stats.returns.assign(episodes, 0.0);
  stats.lengths.assign(episodes, 0);
  stats.mean_x_velocity.assign(episodes, 0.0);
  stats.mean_torso_pitch.assign(episodes, 0.0);
  std::vector<bool> done(episodes, false);
  int remaining = episodes;
  torch::Tensor obs = torch::empty({episodes, obs_dim});
  std::vector<double> actions(static_cast<size_t>(episodes) * act_dim, 0.0);
  std::vector<VectorEnv::SlotStep> steps;
  while (remaining > 0) {
    float* o = obs.data_ptr<float>();
    const auto& src = venv.observations();
    for (size_t i = 0; i < src.size(); ++i) o[i] = static_cast<float>(src[i]);
    torch::Tensor a = policy(obs).contiguous().to(torch::kFloat64);
    if (a.size(0) != episodes || a.size(1) != act_dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          "policy returned actions of shape [", a.size(0), ", ", a.size(1),
          "], expected [", episodes, ", ", act_dim, "]"));
    }
    std::copy(a.data_ptr<double>(), a.data_ptr<double>() + actions.size(),
              actions.begin());
    if (auto s = venv.Step(actions, &steps); !s.ok()) return s;
    for (int i = 0; i < episodes; ++i) {
      if (done[i]) continue;
      stats.returns[i] += steps[i].result.reward;
      stats.lengths[i] += 1;
      stats.mean_x_velocity[i] += steps[i].result.info.x_velocity;
      stats.mean_torso_pitch[i] += o[static_cast<size_t>(i) * obs_dim + 1];
      if (steps[i].episode_ended) {
        done[i] = true;
        --remaining;
      }
    }
  }
  for (int i = 0; i < episodes; ++i) {
    stats.mean_x_velocity[i] /= std::max(stats.lengths[i], 1);
    stats.mean_torso_pitch[i] /= std::max(stats.lengths[i], 1);
  }
  return stats;
}

}  // namespace vte
