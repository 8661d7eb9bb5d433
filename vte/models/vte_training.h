// Training VTE (docs/method.md section 4) on a trajectory dataset, with the
// per-step features computed once: the skill extractor is frozen, so its
// logits are cached per trajectory before the first step (docs/method.md
// section 8). Resumable after kill -9 from the newest complete checkpoint,
// bit-exactly with one compute thread.
//
// Data use: VTE is unsupervised and trains on every split-0 (training)
// episode; labels are never read. Early stopping watches the posterior means
// of a monitor set: the held-out demonstrations (split 1), or, in a dataset
// without any, a seeded 10% of the training episodes. Decoder transitions are
// drawn from all raw steps of a trajectory (not only the strided steps the
// encoder sees), with observations standardised like the encoder's.
//
// Output folder layout:
//   config.pbtxt            the PipelineConfig of the run
//   train.csv               one row per epoch (loss terms, mu change, rate)
//   loss_curve.svg          loss terms and the monitor set's mu change
//   checkpoints/ckpt-<epoch>/  state.pt (model + Adam), state.pbtxt
//   vte.pt                  final weights (LoadVte)
//   model.pbtxt             a ModelManifest: dims, encoder, preprocessing,
//                           observation_stats, embedding_stats (posterior-mean
//                           mean/std over the training episodes), vte config,
//                           files {"vte", "love"}, provenance
//   embeddings.csv          per dataset episode: episode, level, split,
//                           return, length, mu_0.., logvar_0..
//   skill_pooling.csv       (SKILL_LOGITS input only) per episode: episode,
//                           level, split, return, length, e_0.. = the mean
//                           skill logits (the skill-pooling baseline)
#ifndef VTE_MODELS_VTE_TRAINING_H_
#define VTE_MODELS_VTE_TRAINING_H_

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/models/love.h"
#include "vte/models/trajectory_batch.h"
#include "vte/models/vte.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// Per-step encoder features of a packed batch: [B, T, feature_dim], zero on
// padding. For SKILL_LOGITS this wraps the frozen extractor
// (SkillLogitFeatures of its Extract output); for OBS_ACTION_MLP it is
// ObsActionFeatures.
using FeatureFn =
    std::function<absl::StatusOr<torch::Tensor>(const TrajectoryBatch& batch)>;

// The SKILL_LOGITS features of the frozen extractor `love`. A libtorch
// error in Extract comes back as Internal("LOVE Extract: ...").
FeatureFn FrozenLoveFeatures(Love love);

// Cached features of some dataset episodes: features[i] is [T_i, F] for
// dataset episode episodes[i] (T_i its preprocessed length).
struct FeatureCache {
  std::vector<int> episodes;
  std::vector<torch::Tensor> features;
  int64_t feature_dim = 0;
};

// Runs `fn` once over `episodes` in batches of `batch_size` trajectories of
// similar length (under InferenceMode) and keeps each trajectory's rows.
absl::StatusOr<FeatureCache> ComputeFeatures(
    const TrajectoryDataset& ds, const std::vector<int>& episodes,
    const vte::v1::SequencePreprocessing& pre,
    const vte::v1::Standardization* obs_stats, const FeatureFn& fn,
    int batch_size = 16);

// Pads cached rows `rows` (indices into cache.features) into features
// [B, T, F] and mask [B, T].
std::pair<torch::Tensor, torch::Tensor> PadFeatures(
    const FeatureCache& cache, const std::vector<int>& rows);

// Posterior means and log-variances of the cached trajectories, eval mode,
// in batches: two [N, embedding_dim] tensors in cache order.
std::pair<torch::Tensor, torch::Tensor> EmbedCached(Vte& model,
                                                    const FeatureCache& cache,
                                                    int batch_size = 32);

// Writes one row per dataset episode `episodes[i]` (episode, level, split,
// return, length) followed by the columns of each block, <prefix><d> for
// row i of its [N, dim] tensor (embeddings.csv, skill_pooling.csv; the GCPC
// run's embeddings.csv too).
absl::Status WriteEmbeddingCsv(
    const std::string& path, const TrajectoryDataset& ds,
    const std::vector<int>& episodes,
    const std::vector<std::pair<std::string, torch::Tensor>>& blocks);

struct VteTrainingInputs {
  const TrajectoryDataset* dataset = nullptr;
  std::string dataset_path;  // provenance (digest recorded when readable)
  // preprocessing, vte and torch_threads are read; env names the manifest.
  vte::v1::PipelineConfig config;
  VteDims dims;
  // Observation statistics (used when preprocessing.standardize_observations);
  // empty = computed from the training episodes (ComputeObservationStats). A
  // LOVE-fed run must pass the extractor's statistics so both see the same
  // inputs.
  vte::v1::Standardization obs_stats;
  FeatureFn features;
  std::string love_path;  // SKILL_LOGITS: recorded as files["love"]
};

struct VteRunOptions {
  std::string out_dir;
  bool resume = false;
  // Stop (as if killed) after this many epochs in this process; -1 = run to
  // the end. Used by tests and to split a long run into resumed stretches.
  int stop_after_epochs = -1;
  bool progress = true;
  std::string command_line;  // provenance
  // A data-parallel run's group (null: one process). Each rank trains on
  // its shard of every batch; rank 0 alone writes the run folder.
  ProcessGroup* group = nullptr;
};

// Trains, checkpoints every epoch, and on completion (epochs reached or early
// stop) writes vte.pt, model.pbtxt and the embedding tables. FailedPrecondition
// if out_dir already holds checkpoints and !resume.
absl::Status TrainVte(const VteTrainingInputs& inputs,
                      const VteRunOptions& options);

// A finished run folder: its manifest (model.pbtxt) and model (eval mode).
struct VteRun {
  vte::v1::ModelManifest manifest;
  Vte model{nullptr};
};
absl::StatusOr<VteRun> LoadVteRun(const std::string& dir);

// One of the embedding tables of a run folder (embeddings.csv: e = mu;
// skill_pooling.csv: e = pooled logits).
struct EmbeddingTable {
  std::vector<int> episodes;
  std::vector<int> levels;
  std::vector<int> splits;
  std::vector<double> returns;
  torch::Tensor e;  // [N, dim] float32
};
absl::StatusOr<EmbeddingTable> ReadEmbeddingTable(const std::string& path);

// Whether `table` lists every episode of `ds` in order with its level,
// split and return (to 1e-6 relative).
bool EmbeddingTableDescribes(const EmbeddingTable& table,
                             const TrajectoryDataset& ds);

}  // namespace vte

#endif  // VTE_MODELS_VTE_TRAINING_H_
