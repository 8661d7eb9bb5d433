// What a served model answers for a dataset's episodes, as numbers: the
// embedding (posterior mean, then log-variance), the classification
// (predicted level, then one probability per level) or the predicted
// return, one row of doubles per episode.
//
// Thread-safe as VteClient is; `ds` is borrowed for the call.
#ifndef VTE_CLIENT_EPISODE_OUTPUTS_H_
#define VTE_CLIENT_EPISODE_OUTPUTS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"

namespace vte::client {

enum class EpisodeOutput { kEmbedding, kClassification, kReturn };

// The names of an output row's values for the model `metadata` describes:
// mean_<i>... log_variance_<i>..., predicted_level p_<level>..., or
// predicted_return.
std::vector<std::string> EpisodeOutputColumns(
    EpisodeOutput output, const v1::GetModelMetadataResponse& metadata);

struct EpisodeOutputs {
  std::vector<std::vector<double>> rows;  // one per episode, in order
  int64_t model_version = 0;              // the version that answered
};

// One Embed / Classify / PredictReturn call on episodes `episodes` of `ds`
// for `model` (name and version). The server's errors as they come;
// Internal if it answers another number of rows than there were episodes.
absl::StatusOr<EpisodeOutputs> FetchEpisodeOutputs(
    const VteClient& client, EpisodeOutput output, const v1::ModelSpec& model,
    const TrajectoryDataset& ds, const std::vector<int>& episodes);

}  // namespace vte::client

#endif  // VTE_CLIENT_EPISODE_OUTPUTS_H_
