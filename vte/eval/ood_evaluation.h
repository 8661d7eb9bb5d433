// The measurement behind the out-of-distribution score (manifest.ood): the
// three candidate scores (vte/math/ood_statistics.h) of held-out
// in-distribution dataset episodes against episodes that are not from the
// training distribution, the AUROC of each, and the calibration of the
// chosen one.
//
// Splits (of the split-0 episodes with a level, as the heads split them,
// heads_split.h): the Mahalanobis fit uses the heads' train split, the
// thresholds its validation split; the in-distribution evaluation set is
// its test split plus the held-out demonstrations (split 1).
#ifndef VTE_EVAL_OOD_EVALUATION_H_
#define VTE_EVAL_OOD_EVALUATION_H_

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/env.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/models/task_action_box.h"
#include "vte/serving/ood_score.h"
#include "vte/serving/servable.h"

namespace vte {

// obs -> action (act_dim values in the task's action box).
using StepPolicy =
    std::function<void(absl::Span<const double> obs, std::vector<double>* act)>;

// Uniform random actions in `box` (empty: [-1, 1] in every entry).
StepPolicy UniformRandomPolicy(const ActionBox& box, int act_dim,
                               uint64_t seed);
// A SAC actor file (actor.pt or a run's actors/actor-*.pt), acting in `box`
// and sampled as the data collection samples the level policies.
absl::StatusOr<StepPolicy> SacActorPolicy(const std::string& actor_path,
                                          int obs_dim, int act_dim,
                                          int hidden_layers, int hidden_width,
                                          const ActionBox& box, uint64_t seed);

// Appends `episodes` episodes of `policy` in `env` (reset seeds seed,
// seed + 1, ...) to `ds` (each with level -1, split 0 and `name` as its
// policy), so that EmbedDataset embeds them.
absl::Status AppendRollouts(Env& env, int episodes, uint64_t seed,
                            const StepPolicy& policy, const std::string& name,
                            TrajectoryDataset* ds);

// A set of out-of-distribution episodes.
struct OodSet {
  std::string name;         // "random_policy", ...
  std::string description;  // for the report
  TrajectoryDataset episodes;
};

struct OodCandidate {
  vte::v1::OodCalibration::Score score;
  std::vector<float> calibration;      // validation split
  std::vector<float> in_distribution;  // test + demos
  std::map<std::string, std::vector<float>> out_of_distribution;  // by set
  std::map<std::string, double> auroc;                            // by set
  double mean_auroc = 0;
};

struct OodEvaluation {
  GaussianFit fit;  // of the heads' train split
  int train = 0, calibration = 0, in_distribution = 0;
  std::vector<OodCandidate> candidates;  // those the bundle can compute
  int best = 0;                          // highest mean AUROC
};

// Scores every candidate on the dataset's splits (from `embeddings`, the
// EmbedDataset of `ds`) and on each set.
absl::StatusOr<OodEvaluation> EvaluateOod(const Bundle& bundle,
                                          const TrajectoryDataset& ds,
                                          const DatasetEmbeddings& embeddings,
                                          const std::vector<OodSet>& sets,
                                          int batch_size);

// The manifest calibration of candidate `index`.
absl::StatusOr<vte::v1::OodCalibration> CalibrationFor(
    const OodEvaluation& evaluation, int index);

}  // namespace vte

#endif  // VTE_EVAL_OOD_EVALUATION_H_
