// What `vte-trainer imitation-eval` rolls out: a policy and the held-out
// demonstrations, each with the conditioning that policy gets for it. Either
// a bundle's served Act (each demonstration's raw embedding through Embed)
// or an IQ-Learn run's actor on the conditioning it was trained with
// (Known-Abl: the one-hot true level).
//
// Ownership: an ImitationSubject owns what its policy calls (the bundle);
// the policy must not outlive it, and the subject must not move while the
// policy runs (hold it by unique_ptr). Not thread-safe: one evaluation at a
// time. Errors: InvalidArgument for a bundle or run that does not fit the
// dataset (naming both), the loaders' errors otherwise.
#ifndef VTE_EVAL_IMITATION_SUBJECT_H_
#define VTE_EVAL_IMITATION_SUBJECT_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/serving/servable.h"

namespace vte {

struct ImitationSubject {
  std::vector<Demonstration> demos;  // the held-out split, dataset order
  ConditionalPolicy policy;
  // "hopper version 3, CONDITIONAL_IQ (embedding)", "run DIR (one_hot_level)"
  std::string description;
  std::unique_ptr<Bundle> bundle;  // the bundle policy's model, if any
  // The first Act error of a bundle policy (answered with zero actions so an
  // episode batch finishes): check it after the evaluation.
  absl::Status act_error;
};

// The bundle at `bundle_dir` (a version folder) as served. The dataset must
// be of the bundle's task and have held-out demonstrations.
absl::StatusOr<std::unique_ptr<ImitationSubject>> BundleImitationSubject(
    const std::string& bundle_dir, const TrajectoryDataset& data,
    const std::string& dataset_path);

// The IQ-Learn run at `run_dir`: its actor file `actor_path` (empty: the
// run's policy.pt) on the run's conditioning.csv.
absl::StatusOr<std::unique_ptr<ImitationSubject>> RunImitationSubject(
    const std::string& run_dir, const std::string& actor_path,
    const TrajectoryDataset& data, const std::string& dataset_path);

// Writes <out_dir>/imitation.csv (per episode) and imitation.md (the table,
// titled `title`) and returns the table.
absl::StatusOr<std::string> WriteImitationReport(
    const std::string& out_dir, const ImitationResult& result,
    const std::vector<std::string>& level_names, const std::string& title);

}  // namespace vte

#endif  // VTE_EVAL_IMITATION_SUBJECT_H_
