// The perturbation study of the paper (docs/method.md section 7): condition the
// policy on a level's embedding with one dimension shifted by a few standard
// deviations and see what the behaviour does (return, forward speed, torso
// pitch). A dimension that moves the behaviour consistently is one the
// policy reads as "ability".
//
// Every cell of the study runs the same reset seeds, so the cells of one
// level differ only by the conditioning: an unshifted cell and a cell whose
// shifted dimension the policy ignores give identical episodes.
#ifndef VTE_EVAL_PERTURBATION_STUDY_H_
#define VTE_EVAL_PERTURBATION_STUDY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/serving/servable.h"

namespace vte {

struct PerturbationOptions {
  // Shifts in units of each dimension's standard deviation; 0 (the base
  // conditioning) is always run, once per level.
  std::vector<double> shifts = {-2.0, 2.0};
  int episodes = 5;  // deterministic episodes per cell
  uint64_t base_seed = 0;
};

struct PerturbationCell {
  int level = 0;
  int dim = -1;  // -1: the base conditioning (shift 0)
  double shift = 0.0;
  double return_mean = 0.0, return_std = 0.0;
  double speed_mean = 0.0;  // forward speed, mean over the episodes' steps
  double pitch_mean = 0.0;  // torso pitch (rad), likewise
  double length_mean = 0.0;
};

struct PerturbationResult {
  std::vector<PerturbationCell> cells;  // per level: base, then dim x shift
  int dims = 0;
  int levels = 0;
  // The cell of (level, dim, shift); the base cell for dim -1.
  const PerturbationCell* Find(int level, int dim, double shift) const;
};

// The study's base conditioning: per level of `ds`, the mean raw embedding
// (posterior mean; `raw` is EmbedDataset of `ds`) of the level's held-out
// demonstrations (split 1). A level without any gets an empty row.
std::vector<std::vector<float>> DemonstrationMeanEmbeddings(
    const TrajectoryDataset& ds, const DatasetEmbeddings& raw);

// `base[l]` is level l's conditioning, `dim_std[d]` the scale of dimension d
// (both of the policy's conditioning width). InvalidArgument on mismatched
// widths, a non-positive or non-finite scale, or episodes < 1.
absl::StatusOr<PerturbationResult> RunPerturbationStudy(
    const std::string& env_id, const std::vector<std::vector<float>>& base,
    const std::vector<float>& dim_std, const PerturbationOptions& options,
    const ConditionalPolicy& policy);

// The study of a bundle's served Act policy: the base conditioning is
// DemonstrationMeanEmbeddings of `data` through the bundle, the scales are
// the manifest's embedding_stats. InvalidArgument for a dataset of another
// task or a level without held-out demonstrations, FailedPrecondition for a
// manifest without embedding_stats; embedding and Act errors as they come.
absl::StatusOr<PerturbationResult> RunBundlePerturbationStudy(
    const Bundle& bundle, const TrajectoryDataset& data,
    const std::string& dataset_path, const PerturbationOptions& options);

// One row per cell: level, dim, shift, return_mean, return_std, speed_mean,
// pitch_mean, length_mean.
absl::Status WritePerturbationCsv(const std::string& path,
                                  const PerturbationResult& result);

// Per level, the base cell and, per dimension, each metric at every shift.
std::string PerturbationMarkdown(const PerturbationResult& result,
                                 const std::vector<std::string>& level_names,
                                 const std::string& title);

}  // namespace vte

#endif  // VTE_EVAL_PERTURBATION_STUDY_H_
