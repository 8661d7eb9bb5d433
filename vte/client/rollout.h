// Episodes of a MuJoCo environment driven by the server's policy: every step
// sends the observation and the conditioning embedding to Act and applies
// the answer.
//
// The embedding and the policy must come from the same model version (each
// version has its own embedding space), so a rollout pins the version it is
// given (normally the one that answered Embed) instead of following "latest"
// across a hot reload.
#ifndef VTE_CLIENT_ROLLOUT_H_
#define VTE_CLIENT_ROLLOUT_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/client/vte_client.h"
#include "vte/env/env.h"

namespace vte::client {

struct RolloutOptions {
  std::string model;
  int64_t version = 0;  // pin this version (0 = latest at each call)
  bool sample = false;  // sampled instead of deterministic actions
  int max_steps = 0;    // 0 = the environment's time limit
  // > 0: also stream the episode's steps to StreamEmbed (same version) and
  // get an update every `stream_every` steps (and a final one), each passed
  // to `on_stream_update` as it arrives.
  int stream_every = 0;
  std::function<void(const v1::StreamEmbedResponse&)> on_stream_update;
};

struct RolloutEpisode {
  uint64_t seed = 0;
  double ret = 0.0;
  int64_t length = 0;
  bool terminated = false;
  int64_t model_version = 0;  // the version that answered the last Act
  // Per step, row-major, as TrajectoryDataset stores them.
  std::vector<float> observations, next_observations, actions, rewards;
  std::vector<uint8_t> terminals, timeouts;
  // With stream_every: the update of the whole episode.
  v1::StreamEmbedResponse final_stream_update;
};

// One episode from env.Reset(seed). With `sample`, step t's actions are
// seeded with a hash of (seed, t), so an episode replays exactly.
absl::StatusOr<RolloutEpisode> RunEpisode(const VteClient& client, Env& env,
                                          absl::Span<const float> embedding,
                                          const RolloutOptions& options,
                                          uint64_t seed);

}  // namespace vte::client

#endif  // VTE_CLIENT_ROLLOUT_H_
