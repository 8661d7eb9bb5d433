// Trajectory datasets: flat per-step arrays plus an episode table, stored as
// HDF5 in the D4RL layout so h5py / D4RL / Minari users can read them.
//
// File layout (format "vte-trajectories", format_version 1):
//   root attributes  format, format_version, env_id, obs_dim, act_dim,
//                    level_names (variable-length strings), creator,
//                    git_commit, created
//   root datasets    observations (N, obs_dim) float32
//                    next_observations (N, obs_dim) float32
//                    actions (N, act_dim) float32
//                    rewards (N) float32, terminals (N) uint8,
//                    timeouts (N) uint8
//   episodes/        start, length, seed (E) int64; return (E) float64;
//                    level (E) int32; split (E) uint8; policy (E) string
// Every dataset is chunked and compressed (shuffle + deflate 4; numeric ones
// also carry Fletcher-32 checksums) and the file metadata is checksummed
// (HDF5 1.8 object format, readable by HDF5 >= 1.8), so corrupted numbers are
// reported instead of read back. Strings are variable-length UTF-8 (h5py
// reads them as str); HDF5 keeps their bytes in its global heap, which has no
// checksum.
#ifndef VTE_DATA_TRAJECTORY_DATASET_H_
#define VTE_DATA_TRAJECTORY_DATASET_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace vte {

struct EpisodeInfo {
  int64_t start = 0;   // index of the first step in the flat arrays
  int64_t length = 0;  // number of steps
  double ret = 0.0;    // sum of rewards (stored as "return")
  int32_t level = -1;  // index into level_names, -1 if unknown
  uint8_t split = 0;   // 0 = train, 1 = held-out demonstration
  int64_t seed = 0;    // the episode's reset seed
  std::string policy;  // the checkpoint that generated it
};

struct DatasetAttributes {
  std::string env_id;
  int obs_dim = 0;
  int act_dim = 0;
  std::vector<std::string> level_names;
  std::string creator;     // command line that made it
  std::string git_commit;  // of the code that made it
  std::string created;     // ISO-8601 UTC time
};

class TrajectoryDataset {
 public:
  DatasetAttributes attrs;
  // Flat per-step arrays over all N steps, row-major.
  std::vector<float> observations, next_observations, actions, rewards;
  std::vector<uint8_t> terminals, timeouts;
  std::vector<EpisodeInfo> episodes;

  int64_t num_steps() const { return static_cast<int64_t>(rewards.size()); }
  int num_episodes() const { return static_cast<int>(episodes.size()); }

  // Appends one episode; sizes must agree with attrs and `meta.length`, values
  // must be finite, level and split in range. Fills meta.start; if meta.ret is
  // NaN it is computed from `rewards`, otherwise it must match their sum
  // (within 1e-3 relative, as the reader checks). Nothing is appended on error.
  absl::Status AppendEpisode(absl::Span<const float> obs,
                             absl::Span<const float> next_obs,
                             absl::Span<const float> actions,
                             absl::Span<const float> rewards,
                             absl::Span<const uint8_t> terminals,
                             absl::Span<const uint8_t> timeouts,
                             EpisodeInfo meta);

  // Appends all episodes of `other`, which must be valid and have the same
  // env_id, obs_dim, act_dim and level_names. A dataset with no episodes and no
  // env_id adopts `other`'s attributes. Lines of other's creator / git_commit
  // not already present are appended to ours (provenance of merged data);
  // `created` stays ours. Nothing changes on error.
  absl::Status Merge(const TrajectoryDataset& other);

  // Views of episode i's rows; empty if i is out of range.
  absl::Span<const float> EpisodeObservations(int i) const;  // length*obs_dim
  absl::Span<const float> EpisodeActions(int i) const;       // length*act_dim
  absl::Span<const float> EpisodeRewards(int i) const;

  // Everything the reader checks (dims positive, array sizes, episode offsets
  // sorted/contiguous/covering [0, N), lengths > 0, finite observations /
  // next_observations / actions / rewards, terminals and timeouts in {0, 1},
  // level in [-1, len(level_names)), split in {0, 1}, return = sum of rewards
  // within 1e-3 * max(1, |sum|)). Returns InvalidArgument for the first
  // problem, as "<source>: <field>...".
  absl::Status Validate(absl::string_view source = "dataset") const;
};

// Reads and validates a dataset file. NotFound if `path` does not exist,
// DataLoss for a truncated or corrupted file, InvalidArgument for a readable
// file that breaks the format; messages name the path and the field. Files
// written with h5py are accepted as long as they follow the layout: any byte
// order, contiguous or chunked, fixed- or variable-length strings, 1-byte
// enums (numpy bool) for terminals/timeouts; level_names, creator,
// git_commit and created may be absent (read as empty).
absl::StatusOr<TrajectoryDataset> ReadDataset(const std::string& path);

// Atomic: validates `ds`, writes <path>.tmp.<pid>.<n> in the same folder,
// fsyncs, renames (TemporaryPathFor + CommitTemporaryFile). A killed writer
// never leaves a partial file under `path`; a failed one removes its temporary
// file. An empty attrs.created is written as the current UTC time.
absl::Status WriteDataset(const std::string& path, const TrajectoryDataset& ds);

// Reads `path` if it exists, merges `more`, writes atomically: what was
// complete stays. An unreadable existing file is left alone (error returned).
// Appends to one path must be serialised by the caller: two concurrent
// appenders both succeed but the last rename wins.
absl::Status AppendToDataset(const std::string& path,
                             const TrajectoryDataset& more);

// Per-level summary text: episodes, steps, return mean +- std (population),
// min, max, length mean/min/max, split counts (train / held-out).
std::string SummarizeDataset(const TrajectoryDataset& ds);

}  // namespace vte

#endif  // VTE_DATA_TRAJECTORY_DATASET_H_
