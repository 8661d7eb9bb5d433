#include "vte/client/rollout_series.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace vte::client {

double RolloutSeries::std_return() const {
  const double mean = mean_return();
  return std::sqrt(std::max(0.0, sum_squared_return / episodes - mean * mean));
}

absl::StatusOr<RolloutSeries> RunRolloutSeries(
    const VteClient& client, Env& env, const Demonstration& demo,
    const DemonstrationEmbedding& embedding,
    const RolloutSeriesOptions& options,
    const std::function<void(int, const RolloutEpisode&)>& on_episode) {
  RolloutOptions rollout;
  rollout.model = embedding.model;
  rollout.version = embedding.version;
  rollout.sample = options.sample;
  rollout.max_steps = options.max_steps;
  if (options.stream) {
    rollout.stream_every = options.stream_every;
    rollout.on_stream_update = options.on_stream_update;
  }
  const double demo_return = demo.info().ret;
  RolloutSeries series;
  series.episodes = options.episodes;
  series.demo_return = demo_return;
  if (options.record) {
    series.rollouts.attrs = demo.dataset.attrs;
    series.rollouts.attrs.creator = options.creator;
    series.rollouts.attrs.created.clear();
  }
  for (int i = 0; i < options.episodes; ++i) {
    const uint64_t seed = static_cast<uint64_t>(options.first_seed + i);
    auto ep = RunEpisode(client, env, embedding.embedding, rollout, seed);
    if (!ep.ok()) return ep.status();
    if (on_episode) on_episode(i, *ep);
    series.sum_return += ep->ret;
    series.sum_squared_return += ep->ret * ep->ret;
    series.sum_relative_error +=
        std::abs(ep->ret - demo_return) / std::max(1e-9, std::abs(demo_return));
    if (!options.record) continue;
    EpisodeInfo info;
    info.length = ep->length;
    info.ret = ep->ret;
    info.level = -1;  // produced by the conditioned policy, not a level's
    info.seed = static_cast<int64_t>(seed);
    info.policy = absl::StrFormat("vte-server %s v%d demo=%s", rollout.model,
                                  ep->model_version, options.demo_label);
    if (auto s = series.rollouts.AppendEpisode(
            ep->observations, ep->next_observations, ep->actions, ep->rewards,
            ep->terminals, ep->timeouts, info);
        !s.ok()) {
      return s;
    }
  }
  return series;
}

}  // namespace vte::client
