// Behaviour cloning of a conditional policy pi(a | x, c) on a dataset's
// steps, with a fixed conditioning c per episode (e.g. the frozen, z-scored
// embedding of the episode): the tanh-squashed Gaussian actor of SAC and
// IQ-Learn, trained to maximise log pi(a_t | x_t, c_episode) on uniformly
// drawn training steps. Used for the GCPC baselines' Act and for a VTE
// bundle's behaviour-cloned policy.
#ifndef VTE_RL_BC_POLICY_H_
#define VTE_RL_BC_POLICY_H_

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct BcPolicyOptions {
  // The task's action box the dataset's actions live in (empty: [-1, 1]);
  // the policy is trained in it (squashed_gaussian_actor.h).
  std::vector<double> action_low, action_high;
  int layers = 2;
  int64_t hidden = 256;
  double lr = 3e-4;
  int64_t steps = 20000;
  int64_t batch = 256;
  uint64_t seed = 1;
  // Written into out_dir: policy.csv (step, nll every 100 steps) and
  // policy_curve.svg; nothing written if empty.
  std::string out_dir;
  std::string label;  // progress line and plot title
  bool progress = false;
  // Model selection (select_every 0: none, the last weights are returned).
  // Every select_every steps and after the last one, `score` rates the
  // policy in eval mode (lower is better: e.g. its closed-loop imitation
  // error on validation demonstrations) and the best-rated weights are
  // returned. Rows (step, score) go to out_dir/policy_selection.csv.
  int64_t select_every = 0;
  std::function<absl::StatusOr<double>(SquashedGaussianActor&)> score;
  // A data-parallel run's group (null: one process): every rank draws the
  // same global batches and trains on its shard of each, the gradients
  // averaged (vte/dist/data_parallel.h). Rank 0 alone writes out_dir and
  // runs the model selection; the other ranks return the last weights.
  ProcessGroup* group = nullptr;
};

// What model selection chose (both -1 without it).
struct BcSelection {
  int64_t step = -1;
  double score = -1.0;
};

// `conditioning` [num_episodes, C] float32, row e for dataset episode e;
// observations standardised with `obs_stats` when it is non-null. The
// policy's input is concat(standardised x, c). Returns it in eval mode.
absl::StatusOr<SquashedGaussianActor> TrainBcPolicy(
    const TrajectoryDataset& ds, const std::vector<int>& train_episodes,
    const torch::Tensor& conditioning,
    const vte::v1::Standardization* obs_stats, const BcPolicyOptions& options,
    BcSelection* selection = nullptr);

}  // namespace vte

#endif  // VTE_RL_BC_POLICY_H_
