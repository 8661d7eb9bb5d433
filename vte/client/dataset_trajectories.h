// A dataset's episodes as request trajectories: one episode as a
// v1::Trajectory, the episodes a --split / --shard selects, and their
// grouping into calls that keep within the server's limits.
//
// Pure functions of their arguments (thread-compatible); `ds` is borrowed
// for the duration of the call. Episode indices must be valid for `ds`.
#ifndef VTE_CLIENT_DATASET_TRAJECTORIES_H_
#define VTE_CLIENT_DATASET_TRAJECTORIES_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/v1/vte_service.pb.h"

namespace vte::client {

// Episode `episode` of `ds` (observations, actions, steps) into `t`.
void FillTrajectory(const TrajectoryDataset& ds, int episode,
                    v1::Trajectory* t);

// The episodes to process: split "all" | "train" | "heldout", then the
// shard (index i of count: every count-th episode from i). InvalidArgument
// naming the flag (--split, --shard_index / --shard_count) otherwise.
absl::StatusOr<std::vector<int>> SelectEpisodes(const TrajectoryDataset& ds,
                                                const std::string& split,
                                                int shard_index,
                                                int shard_count);

// Splits `episodes` into calls of at most `batch` trajectories that keep
// within the server's limits (trajectories, total steps, message bytes).
// Every call has at least one episode; order is kept.
std::vector<std::vector<int>> PlanCalls(const TrajectoryDataset& ds,
                                        const std::vector<int>& episodes,
                                        int batch,
                                        const v1::ServingLimits& limits);

}  // namespace vte::client

#endif  // VTE_CLIENT_DATASET_TRAJECTORIES_H_
