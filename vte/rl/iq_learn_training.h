// The conditional IQ-Learn training loop (docs/method.md section 5): the expert
// buffer holds the dataset's demonstrations, each transition with its own
// episode's conditioning; every online episode is conditioned on a random
// held-out demonstration (split 1) and its transitions are stored with that
// conditioning. Periodic imitation evaluation, CSV log, curves, atomic
// checkpoints; resumable after kill -9 from the newest complete checkpoint,
// bit-exactly (single thread, same seed).
//
// Observations are standardised with the statistics in the inputs (the
// bundle's, so that the exported policy sees what the bundle gives it).
//
// Output folder layout:
//   config.pbtxt              the config of the run
//   run.pbtxt                 an IqLearnRunInfo: dims, conditioning, sources
//   conditioning.csv          the conditioning of every dataset episode
//   eval.csv                  one row per evaluation (every eval_every steps
//                             and at total_steps): per-level returns and
//                             errors, loss terms, update cost
//   returns.svg               per-level evaluation return versus steps, with
//                             the demonstrations' returns as reference lines
//   imitation_error.svg       mean relative error versus steps
//   actors/actor-<step>.pt    the actor at every evaluation (optional)
//   checkpoints/ckpt-<step>/  agent.pt, replay.bin, state.pbtxt
//   milestone/                the newest checkpoint without replay buffer
//                             (agent.pt, state.pbtxt) with config.pbtxt,
//                             run.pbtxt, conditioning.csv and eval.csv: a
//                             few MB to commit, to continue on a new machine
//   policy.pt                 the final actor (LoadActor, input obs + cond)
#ifndef VTE_RL_IQ_LEARN_TRAINING_H_
#define VTE_RL_IQ_LEARN_TRAINING_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/v1/iq_learn_config.pb.h"

namespace vte {

struct IqLearnInputs {
  const TrajectoryDataset* dataset = nullptr;
  // One vector per dataset episode. On resume the run's conditioning.csv is
  // used instead, and this may be empty (also for a run stopped before its
  // first checkpoint).
  ConditioningTable conditioning;
  // Provenance and observation standardisation (standardize_observations,
  // observation_stats, bundle_*, embedding_stats, dataset_path,
  // command_line); dims, conditioning and network shape are filled in.
  vte::v1::IqLearnRunInfo info;
};

struct IqLearnRunOptions {
  std::string out_dir;
  bool resume = false;
  // When out_dir holds no complete checkpoint: continue the run of this
  // milestone folder (its config, run info, conditioning and eval log are
  // copied into out_dir, and the config given must equal its config but for
  // total_steps). The replay buffer starts empty, so updates pause for
  // learning_starts steps while the policy refills it; the continuation is
  // not bit-exact.
  std::string warm_start_dir;
  // Stop (as if killed) after this many steps in this process; -1 = run to
  // total_steps.
  int64_t stop_after_steps = -1;
  bool progress = true;
  // A data-parallel run's group (null: one process), as SAC's: every rank
  // steps its own copy of the environment with the same seeds and actions
  // and computes its shard of every update (IqLearn::ShareAcross). Rank 0
  // alone writes out_dir (the others read its run files after it has
  // written them) and evaluates.
  ProcessGroup* group = nullptr;
};

// Reads and validates a config file (every field checked, named on error).
absl::StatusOr<vte::v1::IqLearnConfig> ReadIqLearnConfig(
    const std::string& path);
absl::Status ValidateIqLearnConfig(const vte::v1::IqLearnConfig& c);

absl::Status TrainIqLearn(const vte::v1::IqLearnConfig& config,
                          const IqLearnInputs& inputs,
                          const IqLearnRunOptions& options);

// A run folder's run.pbtxt.
absl::StatusOr<vte::v1::IqLearnRunInfo> ReadIqLearnRunInfo(
    const std::string& run_dir);

// The deterministic policy of an actor file of the run `info` describes
// (its policy.pt or an actors/actor-<step>.pt): the observations
// standardised as the run standardised them, then the conditioning. The
// policy holds the actor. LoadActor's errors.
absl::StatusOr<ConditionalPolicy> IqRunActorPolicy(
    const vte::v1::IqLearnRunInfo& info, const std::string& actor_path);

}  // namespace vte

#endif  // VTE_RL_IQ_LEARN_TRAINING_H_
