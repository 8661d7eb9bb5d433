// What a conditional policy is conditioned on, per dataset episode: the
// episode's z-scored VTE embedding, or (Known-Abl) its one-hot true level.
// Computed once per dataset (the encoder is frozen) and kept beside the run
// as conditioning.csv.
#ifndef VTE_RL_CONDITIONING_TABLE_H_
#define VTE_RL_CONDITIONING_TABLE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

using ActConditioning = v1::ModelManifest::ActConditioning;

// "embedding" or "one_hot_level" (the --conditioning flag's values; the enum
// names EMBEDDING / ONE_HOT_LEVEL too); InvalidArgument naming the value
// otherwise.
absl::StatusOr<ActConditioning> ParseActConditioning(absl::string_view name);
// "embedding" or "one_hot_level" (flag values, table titles); "unspecified".
std::string ActConditioningName(ActConditioning c);
// A manifest's conditioning: act_conditioned_on, or for versions published
// before it the name in act_conditioning (empty: EMBEDDING). Unimplemented,
// naming the field, for a name this build does not serve.
absl::StatusOr<ActConditioning> ActConditioningOf(const v1::ModelManifest& m);

struct ConditioningTable {
  ActConditioning kind = v1::ModelManifest::ACT_CONDITIONING_UNSPECIFIED;
  int dim = 0;                // width of one vector
  std::vector<float> values;  // episodes x dim, row-major, dataset order

  int rows() const {
    return dim > 0 ? static_cast<int>(values.size()) / dim : 0;
  }
  absl::Span<const float> Row(int episode) const {
    return absl::MakeConstSpan(values).subspan(
        static_cast<size_t>(episode) * dim, dim);
  }
};

// The one-hot true level of every episode (InvalidArgument if an episode
// has no level).
absl::StatusOr<ConditioningTable> OneHotLevelConditioning(
    const TrajectoryDataset& ds);

// Checks kind, dim, one row per dataset episode and finite values.
absl::Status ValidateConditioning(const ConditioningTable& table,
                                  const TrajectoryDataset& ds);

// CSV with columns episode, level, split, return, c_0 .. c_{dim-1}
// (numbers round-trip exactly); the kind is not stored.
absl::Status WriteConditioningCsv(const std::string& path,
                                  const TrajectoryDataset& ds,
                                  const ConditioningTable& table);
absl::StatusOr<ConditioningTable> ReadConditioningCsv(const std::string& path,
                                                      ActConditioning kind);

// The held-out demonstrations (split 1), in dataset order.
std::vector<int> DemonstrationEpisodes(const TrajectoryDataset& ds);
// The training episodes (split 0), in dataset order.
std::vector<int> TrainingEpisodes(const TrajectoryDataset& ds);
// Validation demonstrations for model selection: of `episodes`, the last
// `per_level` of each level (fewer where a level has fewer), latest first.
std::vector<int> ValidationEpisodes(const TrajectoryDataset& ds,
                                    const std::vector<int>& episodes,
                                    int per_level);

}  // namespace vte

#endif  // VTE_RL_CONDITIONING_TABLE_H_
