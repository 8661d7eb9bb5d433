// A dataset's episodes through a served model, written as a CSV file: one
// row per episode (episode, level, return, length, the output's values,
// model_version), computed in batched calls that keep within the server's
// limits. The file is replaced atomically: rows go to a temporary file next
// to it, renamed over it once complete.
//
// Runs on the caller's thread; `client`, `ds` and `on_progress` are used
// only during the call.
#ifndef VTE_CLIENT_DATASET_CSV_H_
#define VTE_CLIENT_DATASET_CSV_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/client/episode_outputs.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"

namespace vte::client {

struct DatasetCsvOptions {
  std::string model;
  EpisodeOutput output = EpisodeOutput::kEmbedding;
  int batch = 64;  // trajectories per call at most (the limits may cut it)
};

struct DatasetCsvSummary {
  int64_t episodes = 0;  // rows written
  int64_t calls = 0;
};

// Writes `episodes` of `ds` to `path`. The model's latest version at the
// start is pinned for every call (one version for the whole file);
// `on_progress(done)` (may be empty) runs after each call with the episodes
// done so far. Errors: GetModelMetadata's, FetchEpisodeOutputs', and the
// file's (CsvWriter, CommitTemporaryFile). `path` is left as it was on any
// error; a failed call also removes the temporary file (a failed write
// leaves it behind, as vte-client always has).
absl::StatusOr<DatasetCsvSummary> WriteDatasetCsv(
    const VteClient& client, const TrajectoryDataset& ds,
    const std::vector<int>& episodes, const DatasetCsvOptions& options,
    const std::string& path, const std::function<void(int64_t)>& on_progress);

}  // namespace vte::client

#endif  // VTE_CLIENT_DATASET_CSV_H_
