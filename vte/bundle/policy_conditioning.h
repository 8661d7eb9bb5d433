// The embedding conditioning of a conditional policy, from a bundle: every
// dataset episode's posterior mean (Bundle::Embed, the frozen encoder),
// z-scored with the manifest's embedding_stats, as Bundle::Act does before
// the policy sees it. Works for VTE and VTE-MLP bundles alike.
#ifndef VTE_BUNDLE_POLICY_CONDITIONING_H_
#define VTE_BUNDLE_POLICY_CONDITIONING_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/rl/conditioning_table.h"
#include "vte/serving/servable.h"
#include "vte/v1/iq_learn_config.pb.h"

namespace vte {

// (raw - mean) / std per dimension; raw holds rows of stats.mean_size().
std::vector<float> ZScoreEmbeddings(const vte::v1::Standardization& stats,
                                    absl::Span<const float> raw);

// The conditioning table of every dataset episode (EmbedDataset, then
// ZScoreEmbeddings). FailedPrecondition if the bundle has no
// embedding_stats; InvalidArgument if the dataset does not fit it (env,
// dims).
absl::StatusOr<ConditioningTable> EmbeddingConditioning(
    const Bundle& bundle, const TrajectoryDataset& ds);

// What an IQ-Learn run records about a bundle (IqLearnRunInfo): name,
// version, folder, encoder digest, embedding and observation statistics.
vte::v1::IqLearnRunInfo RunInfoFromBundle(const Bundle& bundle,
                                          const std::string& bundle_dir);

// A table of `kind` for every episode of `ds`: EmbeddingConditioning through
// `bundle`, or the one-hot true level. Their errors.
absl::StatusOr<ConditioningTable> ConditioningFor(ActConditioning kind,
                                                  const Bundle& bundle,
                                                  const TrajectoryDataset& ds);

// Checks that the dataset and the bundle are of task `env_id`
// (InvalidArgument naming the files otherwise).
absl::Status CheckSameTask(const std::string& env_id,
                           const TrajectoryDataset& ds,
                           const std::string& dataset_path,
                           const Bundle& bundle, const std::string& bundle_dir);

}  // namespace vte

#endif  // VTE_BUNDLE_POLICY_CONDITIONING_H_
