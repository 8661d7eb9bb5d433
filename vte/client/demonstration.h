// A demonstration: one episode of a trajectory dataset file, and its
// embedding by a served model (what a conditioned rollout starts from).
//
// Thread-compatible values; the functions borrow their arguments for the
// duration of the call and may be called from any thread (VteClient is
// thread-safe). Errors come back as absl::Status, never as exceptions.
#ifndef VTE_CLIENT_DEMONSTRATION_H_
#define VTE_CLIENT_DEMONSTRATION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"

namespace vte::client {

struct Demonstration {
  std::string path;           // the dataset file
  TrajectoryDataset dataset;  // all of it
  int episode = 0;            // the demonstration, a valid episode index

  const EpisodeInfo& info() const { return dataset.episodes[episode]; }
  // The episode's level name; "unknown" for a level the file does not name.
  std::string level_name() const;
};

// Reads `path` (ReadDataset's errors) and checks it has episode `episode`:
// InvalidArgument "--demo: <path> has <n> episodes, no episode <episode>"
// otherwise.
absl::StatusOr<Demonstration> ReadDemonstration(const std::string& path,
                                                int episode);

struct DemonstrationEmbedding {
  std::string model;  // as asked for
  // GetModelMetadata of the model's latest version at the time of the call.
  v1::GetModelMetadataResponse metadata;
  // The version that answered Embed: rollouts must pin it (each version has
  // its own embedding space).
  int64_t version = 0;
  std::vector<float> embedding;  // the posterior mean
};

// Fetches `model`'s metadata, checks that it takes the dataset's obs_dim and
// act_dim (InvalidArgument naming both otherwise), and embeds the episode
// with the metadata's version pinned. The server's errors as they come;
// Internal if Embed answers other than one embedding.
absl::StatusOr<DemonstrationEmbedding> EmbedDemonstration(
    const VteClient& client, const std::string& model,
    const Demonstration& demo);

}  // namespace vte::client

#endif  // VTE_CLIENT_DEMONSTRATION_H_
