#include "vte/client/dataset_trajectories.h"

#include <algorithm>
#include <cstdint>
#include <limits>

#include "absl/strings/str_cat.h"

namespace vte::client {

void FillTrajectory(const TrajectoryDataset& ds, int episode,
                    v1::Trajectory* t) {
  auto obs = ds.EpisodeObservations(episode);
  auto act = ds.EpisodeActions(episode);
  t->set_steps(ds.episodes[episode].length);
  t->mutable_observations()->Add(obs.begin(), obs.end());
  t->mutable_actions()->Add(act.begin(), act.end());
}

absl::StatusOr<std::vector<int>> SelectEpisodes(const TrajectoryDataset& ds,
                                                const std::string& split,
                                                int shard_index,
                                                int shard_count) {
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    return absl::InvalidArgumentError(
        absl::StrCat("--shard_index ", shard_index, " / --shard_count ",
                     shard_count, ": need 0 <= index < count"));
  }
  int want = -1;
  if (split == "train") {
    want = 0;
  } else if (split == "heldout") {
    want = 1;
  } else if (split != "all") {
    return absl::InvalidArgumentError(
        absl::StrCat("--split: '", split, "', expected all, train or heldout"));
  }
  std::vector<int> out;
  for (int i = shard_index; i < ds.num_episodes(); i += shard_count) {
    if (want < 0 || ds.episodes[i].split == want) out.push_back(i);
  }
  return out;
}

std::vector<std::vector<int>> PlanCalls(const TrajectoryDataset& ds,
                                        const std::vector<int>& episodes,
                                        int batch,
                                        const v1::ServingLimits& limits) {
  // a limit the server did not state (0) does not bind
  auto limit = [](int64_t v) {
    return v > 0 ? v : std::numeric_limits<int64_t>::max();
  };
  const int64_t max_count = std::max<int64_t>(
      1, std::min<int64_t>(batch, limit(limits.max_trajectories_per_call())));
  const int64_t max_steps = limit(limits.max_total_steps_per_call());
  // request bytes: 4 per value plus framing; keep a margin under the limit
  const int64_t max_bytes = limits.max_message_bytes() > 0
                                ? limits.max_message_bytes() * 9 / 10
                                : limit(0);
  const int64_t bytes_per_step = 4 * (ds.attrs.obs_dim + ds.attrs.act_dim) + 2;
  std::vector<std::vector<int>> calls;
  std::vector<int> current;
  int64_t steps = 0, bytes = 0;
  for (int e : episodes) {
    const int64_t len = ds.episodes[e].length;
    const int64_t b = len * bytes_per_step + 32;
    if (!current.empty() &&
        (static_cast<int64_t>(current.size()) >= max_count ||
         steps + len > max_steps || bytes + b > max_bytes)) {
      calls.push_back(std::move(current));
      current.clear();
      steps = bytes = 0;
    }
    current.push_back(e);
    steps += len;
    bytes += b;
  }
  if (!current.empty()) calls.push_back(std::move(current));
  return calls;
}

}  // namespace vte::client
