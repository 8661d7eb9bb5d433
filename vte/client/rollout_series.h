// A series of conditioned episodes from consecutive reset seeds (RunEpisode
// for each), their return statistics against the demonstration's return,
// and optionally the episodes themselves as a trajectory dataset.
//
// Runs on the caller's thread, one episode after the other; `env` and the
// callbacks are used only during the call and are not retained.
#ifndef VTE_CLIENT_ROLLOUT_SERIES_H_
#define VTE_CLIENT_ROLLOUT_SERIES_H_

#include <cstdint>
#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "vte/client/demonstration.h"
#include "vte/client/rollout.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/env.h"

namespace vte::client {

struct RolloutSeriesOptions {
  int episodes = 1;
  int64_t first_seed = 0;  // episode i resets with seed first_seed + i
  bool sample = false;     // sampled instead of deterministic actions
  int max_steps = 0;       // per episode; 0 = the environment's time limit
  // Also stream every episode's steps to StreamEmbed, with an update every
  // `stream_every` (>= 1) steps and a final one, each passed to
  // `on_stream_update` (may be empty) as it arrives.
  bool stream = false;
  int stream_every = 50;
  std::function<void(const v1::StreamEmbedResponse&)> on_stream_update;
  // Keep the episodes in RolloutSeries::rollouts: the demonstration's
  // dataset attributes with `creator` (and no `created`, so writing stamps
  // it); each episode's policy reads "vte-server <model> v<version>
  // demo=<demo_label>", its level is -1 (not a level's policy).
  bool record = false;
  std::string creator;
  std::string demo_label;
};

struct RolloutSeries {
  int episodes = 0;
  double demo_return = 0.0;  // the demonstration's
  double sum_return = 0.0, sum_squared_return = 0.0;
  // Sum over episodes of |R - demo_return| / max(1e-9, |demo_return|).
  double sum_relative_error = 0.0;
  TrajectoryDataset rollouts;  // with `record`

  // NaN without episodes.
  double mean_return() const { return sum_return / episodes; }
  double std_return() const;  // population
  // The paper's imitation error, in percent: the mean relative error.
  double relative_error_percent() const {
    return 100.0 * sum_relative_error / episodes;
  }
};

// Runs options.episodes episodes of `env` (RunEpisode) conditioned on
// `embedding`, with the model and the version that embedded `demo` pinned,
// calling `on_episode(i, episode)` (may be empty) after episode i. Stops at
// the first failure: RunEpisode's errors, or AppendEpisode's with `record`.
absl::StatusOr<RolloutSeries> RunRolloutSeries(
    const VteClient& client, Env& env, const Demonstration& demo,
    const DemonstrationEmbedding& embedding,
    const RolloutSeriesOptions& options,
    const std::function<void(int, const RolloutEpisode&)>& on_episode);

}  // namespace vte::client

#endif  // VTE_CLIENT_ROLLOUT_SERIES_H_
