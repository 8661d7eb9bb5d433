// Training GCPC / GCPC-NR (vte/models/gcpc.h) on a trajectory dataset, then
// the conditional policy that answers Act for it. Resumable after kill -9
// from the newest complete checkpoint (vte/train/epoch_loop.h),
// bit-exactly with one compute thread.
//
// Data use, as for VTE: the encoder is unsupervised and trains on every
// split-0 (training) episode; levels are never read. GCPC reads each
// episode's return (the goal token) standardised with the training
// episodes' mean and std; GCPC-NR reads no reward at all. Early stopping
// watches the reconstruction MSE of a monitor set (the held-out
// demonstrations, split 1, or a seeded 10% of the training episodes without
// any) under a fixed seeded mask, in eval mode.
//
// Then, with the encoder frozen: the embeddings of every episode, their
// per-dimension statistics over the training episodes, and a tanh-squashed
// Gaussian pi(a | x, e) (vte::SquashedGaussianActor, the class of VTE's
// decoder) trained by behaviour cloning on uniformly drawn training steps,
// conditioned on the z-scored embedding of the step's episode, with
// observations standardised like the encoder's. That is exactly what the
// bundle feeds it at Act (manifest act_policy BEHAVIOUR_CLONING,
// act_conditioned_on EMBEDDING).
//
// Output folder layout:
//   config.pbtxt           the GcpcRunConfig of the run
//   train.csv              one row per epoch (loss, monitor MSE, rate)
//   loss_curve.svg         training and monitor reconstruction MSE
//   checkpoints/ckpt-<epoch>/  state.pt (model + Adam), state.pbtxt
//   gcpc.pt                final weights (LoadGcpc)
//   policy.pt              the BC policy; policy.csv / policy_curve.svg its
//                          negative log-likelihood
//   model.pbtxt            a ModelManifest: encoder GCPC or GCPC_NR, dims,
//                          embedding_dim, preprocessing, observation_stats,
//                          embedding_stats, gcpc config, act_* fields, files
//                          {"gcpc", "policy"}, provenance
//   embeddings.csv         per dataset episode: episode, level, split,
//                          return, length, mu_0.. (the embedding; read by
//                          vte-trainer heads like a VTE run's)
#ifndef VTE_MODELS_GCPC_TRAINING_H_
#define VTE_MODELS_GCPC_TRAINING_H_

#include <torch/torch.h>

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/models/gcpc.h"
#include "vte/models/trajectory_batch.h"
#include "vte/v1/gcpc_config.pb.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// Dataset episodes `episodes` packed with `pre` (and `obs_stats` if set),
// with their returns [B] (float32).
struct GcpcBatch {
  TrajectoryBatch batch;
  torch::Tensor returns;
};
GcpcBatch PackEpisodes(const TrajectoryDataset& ds,
                       const std::vector<int>& episodes,
                       const vte::v1::SequencePreprocessing& pre,
                       const vte::v1::Standardization* obs_stats);

// Embeddings of `episodes` in eval mode, in batches: [N, embedding_dim].
torch::Tensor EmbedEpisodes(Gcpc& model, const TrajectoryDataset& ds,
                            const std::vector<int>& episodes,
                            const vte::v1::SequencePreprocessing& pre,
                            const vte::v1::Standardization* obs_stats,
                            int batch_size = 32);

struct GcpcTrainingInputs {
  const TrajectoryDataset* dataset = nullptr;
  std::string dataset_path;  // provenance (digest recorded when readable)
  vte::v1::GcpcRunConfig config;
};

struct GcpcRunOptions {
  std::string out_dir;
  bool resume = false;
  // Stop (as if killed) after this many epochs in this process; -1 = run to
  // the end.
  int stop_after_epochs = -1;
  bool progress = true;
  std::string command_line;  // provenance
  // A data-parallel run's group (null: one process): each rank trains the
  // encoder on its shard of every batch; rank 0 alone writes the run folder
  // and trains the policy.
  ProcessGroup* group = nullptr;
};

// Trains, checkpoints every epoch, and on completion (epochs reached or
// early stop) trains the policy and writes gcpc.pt, policy.pt, model.pbtxt
// and embeddings.csv. FailedPrecondition if out_dir already holds
// checkpoints and !resume.
absl::Status TrainGcpc(const GcpcTrainingInputs& inputs,
                       const GcpcRunOptions& options);

}  // namespace vte

#endif  // VTE_MODELS_GCPC_TRAINING_H_
