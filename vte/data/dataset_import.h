// Foreign trajectory files into a TrajectoryDataset (vte-trainer import):
// D4RL's flat HDF5 layout and Minari's per-episode one, one or several
// inputs, each optionally a named level, validated like our own files.
//
//   D4RL   FILE: observations (N, obs_dim), actions (N, act_dim), rewards
//          (N), terminals (N), timeouts (N), optionally next_observations
//          (N, obs_dim); an episode ends at a step whose terminal or timeout
//          flag is set. Without next_observations, a step's next observation
//          is the episode's following one (its own for the last step).
//   Minari DIR: DIR/data/main_data.hdf5 with groups episode_<k> (taken in
//          order of k) holding observations (T + 1, obs_dim), actions
//          (T, act_dim), rewards, terminations and truncations (T); the last
//          step must carry one of the two flags.
//
// Numbers may be stored as any integer or float type (Minari writes
// float64); flags as integers or numpy bool. Returns are recomputed from the
// rewards. Threading: none shared. Errors: InvalidArgument (NotFound for a
// missing file) naming the file and the field, e.g. "a.hdf5: actions has
// 999 rows, observations 1000"; DataLoss for an unreadable file. Nothing is
// returned in part.
#ifndef VTE_DATA_DATASET_IMPORT_H_
#define VTE_DATA_DATASET_IMPORT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"

namespace vte {

enum class ForeignFormat { kD4rl, kMinari };

// "d4rl" or "minari"; InvalidArgument otherwise.
absl::StatusOr<ForeignFormat> ParseForeignFormat(const std::string& name);

struct ImportSource {
  ForeignFormat format = ForeignFormat::kD4rl;
  std::string path;   // the D4RL file or the Minari dataset folder
  std::string level;  // its episodes' level name; empty: unlabelled (-1)
};

struct ImportOptions {
  std::string env_id;  // recorded as the dataset's task; required
  // Per level (or, unlabelled, over all episodes), this many of its last
  // episodes become held-out demonstrations (split 1).
  int demos_per_level = 0;
  std::string creator;  // the command line, recorded in the file
};

// All sources' episodes in order, levels named in order of first
// appearance. InvalidArgument when the sources disagree on dimensions, a
// level has fewer than demos_per_level + 1 episodes, or a file is malformed.
absl::StatusOr<TrajectoryDataset> ImportTrajectories(
    const std::vector<ImportSource>& sources, const ImportOptions& options);

}  // namespace vte

#endif  // VTE_DATA_DATASET_IMPORT_H_
