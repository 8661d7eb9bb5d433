#include "bench/synthetic_dataset.h"

#include <cmath>
#include <limits>
#include <vector>

#include "vte/env/tasks.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"

namespace vte::bench {

absl::StatusOr<TrainingBenchInput> LoadTrainingBenchInput(
    const std::string& config_path, int64_t trajectories,
    double short_fraction) {
  TrainingBenchInput in;
  VTE_ASSIGN_OR_RETURN(in.config,
                       ReadTextProto<vte::v1::PipelineConfig>(config_path));
  VTE_ASSIGN_OR_RETURN(auto env, MakeEnv(in.config.env()));
  in.spec = env->spec();
  TrajectoryDataset& ds = in.dataset;
  ds.attrs.env_id = in.spec.id;
  ds.attrs.obs_dim = in.spec.obs_dim;
  ds.attrs.act_dim = in.spec.act_dim;
  ds.attrs.level_names = {"low", "medium", "expert"};
  const int full = in.spec.max_episode_steps;
  Rng rng(1);
  for (int64_t e = 0; e < trajectories; ++e) {
    const int len = rng.Uniform() < short_fraction
                        ? full / 10 + static_cast<int>(rng.UniformInt(
                                          3 * static_cast<uint64_t>(full) / 10))
                        : full;
    std::vector<float> obs(static_cast<size_t>(len) * in.spec.obs_dim),
        act(static_cast<size_t>(len) * in.spec.act_dim), rew(len, 0.0f);
    std::vector<uint8_t> term(len, 0), timeout(len, 0);
    for (float& v : obs) v = static_cast<float>(rng.Normal());
    for (float& v : act) v = static_cast<float>(std::tanh(rng.Normal()));
    timeout[len - 1] = 1;
    EpisodeInfo meta;
    meta.length = len;
    meta.ret = std::numeric_limits<double>::quiet_NaN();
    meta.level = static_cast<int>(e % 3);
    meta.split = e < 30 ? 1 : 0;
    VTE_RETURN_IF_ERROR(
        ds.AppendEpisode(obs, obs, act, rew, term, timeout, meta));
  }
  return in;
}

}  // namespace vte::bench
