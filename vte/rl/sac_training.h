// The SAC training loop: collect with the current policy, update, evaluate,
// checkpoint, log. Resumable after kill -9 from the newest complete
// checkpoint, bit-exactly (single thread, same seed).
//
// Output folder layout:
//   config.pbtxt                the config of the run
//   eval.csv                    one row per evaluation
//   learning_curve.svg          evaluation return versus steps
//   actors/actor-<step>.pt      the actor at every evaluation (level
//   candidates) checkpoints/ckpt-<step>/    agent.pt, replay.bin, state.pbtxt
//   milestone/                  agent.pt + state.pbtxt of the newest checkpoint
//                               without the replay buffer (small enough to
//                               commit; a fresh machine warm-starts from it)
#ifndef VTE_RL_SAC_TRAINING_H_
#define VTE_RL_SAC_TRAINING_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/dist/process_group.h"
#include "vte/v1/sac_config.pb.h"

namespace vte {

struct SacRunOptions {
  std::string out_dir;
  bool resume = false;
  // Stop (as if killed) after this many steps in this process; -1 = run to
  // total_steps. Used by tests and to split work into sessions.
  int64_t stop_after_steps = -1;
  bool progress = true;
  // When out_dir holds no complete checkpoint: continue from this milestone
  // folder (networks, optimisers, step counter) with an empty replay buffer
  // that is refilled by the current policy for learning_starts steps before
  // updates resume. Not bit-exact with an uninterrupted run, by design.
  std::string warm_start_dir;
  // A data-parallel run's group (null: one process): every rank steps its
  // own copy of the environment with the same seeds and actions, so the
  // replay buffers stay identical, and computes its shard of every update
  // (Sac::ShareAcross). Rank 0 alone evaluates and writes out_dir; every
  // rank resumes from it.
  ProcessGroup* group = nullptr;
};

// Reads and validates a config file (every field checked, named on error).
absl::StatusOr<vte::v1::SacConfig> ReadSacConfig(const std::string& path);
absl::Status ValidateSacConfig(const vte::v1::SacConfig& c);

absl::Status TrainSac(const vte::v1::SacConfig& config,
                      const SacRunOptions& options);

// The newest checkpoint folder under out_dir/checkpoints whose files match
// their digests; NotFound if none.
absl::StatusOr<std::string> LatestValidCheckpoint(const std::string& out_dir);

}  // namespace vte

#endif  // VTE_RL_SAC_TRAINING_H_
