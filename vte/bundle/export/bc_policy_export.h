// A behaviour-cloned conditional policy for an existing bundle: embeds the
// dataset through the bundle (as served), trains pi(a | x, e) by behaviour
// cloning on the frozen, z-scored embeddings of its training episodes
// (vte/rl/bc_policy.h), and writes a new version of the bundle's model =
// the old weights and manifest + the policy as files["policy"] with
// act_policy BEHAVIOUR_CLONING, so Act answers with it instead of the
// VTE decoder. Also Known-Abl by the same learner: the policy cloned on
// the one-hot true level instead of the embedding.
#ifndef VTE_BUNDLE_EXPORT_BC_POLICY_EXPORT_H_
#define VTE_BUNDLE_EXPORT_BC_POLICY_EXPORT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/rl/bc_policy.h"

namespace vte {

struct BcPolicyExportOptions {
  std::string bundle_dir;    // models/<name>/<version>: the starting point
  std::string models_root;   // the new version goes to models_root/<name>/
  std::string name;          // default: the bundle's name
  std::string work_dir;      // policy.pt, policy.csv and its curve
  std::string dataset_path;  // provenance (digested into the manifest)
  std::string command_line;
  BcPolicyOptions policy;  // its out_dir is set to work_dir
  // Closed-loop model selection (0: none): the last k training episodes of
  // each level are held out of the cloning as validation demonstrations,
  // and every policy.select_every steps the policy runs one deterministic
  // episode conditioned on each; the weights with the lowest mean imitation
  // error are kept. The test demonstrations (split 1) are never looked at.
  int validation_demos_per_level = 0;
};

// Trains on the split-0 episodes of `ds` (which must be the bundle's
// environment); returns the new version number. Data-parallel (a group in
// options.policy): every rank trains, rank 0 alone writes and exports, the
// others return 0.
absl::StatusOr<int64_t> ExportBcPolicy(const BcPolicyExportOptions& options,
                                       const TrajectoryDataset& ds);

// Known-Abl: the same policy trained on the same steps, conditioned on each
// episode's one-hot true level (the bundle supplies only the observation
// statistics, so both policies see the same inputs). Act is given
// embeddings, so this policy cannot be served; it is written as a policy
// run folder, work_dir/{run.pbtxt, conditioning.csv, policy.pt}, which
// `vte-trainer imitation-eval --run` evaluates as it does an IQ-Learn run
// (by rank 0 alone in a data-parallel run).
absl::Status TrainKnownLevelBcPolicy(const BcPolicyExportOptions& options,
                                     const TrajectoryDataset& ds);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_BC_POLICY_EXPORT_H_
