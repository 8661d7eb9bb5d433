// Training of the LOVE skill extractor (stage 1, `vte-trainer love`): Adam
// (amsgrad) over batches of whole trajectories, Gumbel temperature annealing,
// the constraint-driven InfoCost coefficient, periodic model selection by the
// clustering error of pooled skill logits on held-out trajectories, atomic
// checkpoints and resume after kill -9.
//
// Output folder layout:
//   config.pbtxt               the PipelineConfig of the run
//   train.csv                  loss terms, averaged over every log_every steps
//   eval.csv                   held-out clustering error and loss per
//   evaluation loss_curve.svg             training loss terms versus steps
//   clustering_error.svg       held-out clustering error versus steps
//   love.pt                    the selected extractor (see SelectionSignal)
//   love_manifest.pbtxt        ModelManifest: dims, level names, preprocessing,
//                              observation statistics, LoveConfig, love.pt
//                              digest
//   checkpoints/ckpt-<step>/   model.pt (weights + optimiser), best.pt,
//                              state.pbtxt (LoveTrainingCheckpoint with
//                              digests)
#ifndef VTE_MODELS_LOVE_TRAINING_H_
#define VTE_MODELS_LOVE_TRAINING_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/models/love.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

struct LoveRunOptions {
  std::string out_dir;
  bool resume = false;
  // Stop (as if killed) after this many steps in this process; -1 = run to
  // the end. Used by tests and to split a long run into resumed stretches.
  int64_t stop_after_steps = -1;
  bool progress = true;
  // Recorded in the manifest's provenance (and digested) when set.
  std::string dataset_path;
  // A data-parallel run's group (null: one process). Each rank trains on
  // its shard of every batch with the global batch's statistics (LoveShard);
  // every batch must then hold at least one trajectory per rank. Rank 0
  // alone writes the run folder; every rank resumes from it.
  ProcessGroup* group = nullptr;
};

struct LoveTrainingResult {
  std::string model_path;   // out_dir/love.pt ("" if no evaluation ran yet)
  int64_t steps = 0;        // optimiser steps done (over every resumption)
  int64_t total_steps = 0;  // epochs x steps per epoch
  int64_t steps_per_epoch = 0;
  int64_t best_step = -1;       // step of the model in love.pt
  double best_selection = 0.0;  // its selection signal (see SelectionSignal)
  bool selection_is_clustering = false;
  bool stopped_early = false;  // the clustering error reached the threshold
  double seconds_per_epoch =
      0.0;  // measured in this process (0 if no step ran)
  int train_trajectories = 0;
  int heldout_trajectories = 0;
};

// Which episodes train the extractor and which ones give the selection
// signal: the held-out demonstrations (split = 1) when there are at least two
// with a known level, otherwise a seeded `heldout_fraction` of the training
// episodes (at least one, when there are two or more).
struct LoveSplit {
  std::vector<int> train;
  std::vector<int> heldout;
};
LoveSplit SplitEpisodes(const TrajectoryDataset& data,
                        const vte::v1::LoveConfig& config);

// Per-dimension mean and standard deviation of the observations of
// `episodes` (every step); a standard deviation below 1e-6 is stored as 1.
vte::v1::Standardization ComputeObservationStats(
    const TrajectoryDataset& data, const std::vector<int>& episodes);

// The selection signal: K-Means (k = number of levels, seeded, 10 restarts)
// on the mean-pooled skill logits of `episodes`, clustering error after the
// optimal matching of clusters to levels. The levels are read only here, for
// model selection and early stopping, never for training. NaN when fewer
// than two of `episodes` have a known level.
double HeldoutClusteringError(Love& love, const TrajectoryDataset& data,
                              const std::vector<int>& episodes,
                              const vte::v1::SequencePreprocessing& pre,
                              const vte::v1::Standardization& obs_stats,
                              uint64_t seed);

// Checks the parts of a PipelineConfig this stage reads (env, preprocessing,
// love, torch_threads); InvalidArgument naming the field.
absl::Status ValidateLoveStage(const vte::v1::PipelineConfig& config);

// Trains (or, with options.resume, continues) the extractor on `data`.
// A collective that fails is Unavailable naming the ranks that stopped.
// Refuses an out_dir that already holds checkpoints unless resuming. The
// model selection keeps the lowest held-out clustering error (ties: the
// earlier step); without level labels, the lowest held-out negative ELBO.
// Training stops early once the clustering error is <= stop_clustering_error.
absl::StatusOr<LoveTrainingResult> TrainLove(
    const TrajectoryDataset& data, const vte::v1::PipelineConfig& config,
    const LoveRunOptions& options);

// A trained extractor as written by TrainLove: love.pt checked against the
// digest in love_manifest.pbtxt, loaded in eval mode.
struct TrainedLove {
  Love love{nullptr};
  vte::v1::ModelManifest manifest;
};
absl::StatusOr<TrainedLove> LoadTrainedLove(const std::string& out_dir);

}  // namespace vte

#endif  // VTE_MODELS_LOVE_TRAINING_H_
