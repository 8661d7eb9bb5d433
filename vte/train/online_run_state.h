// What an online RL loop (SAC, conditional IQ-Learn) carries across a
// resumable checkpoint besides its agent: the counters, the episode in
// progress, both random streams and the simulator mid-episode, plus the
// replay buffer beside the agent's tensors. Each algorithm keeps its own
// extras (SAC's update origin, IQ-Learn's demonstration) in the same
// TrainingCheckpoint, so resuming continues bit-exactly either way.
#ifndef VTE_TRAIN_ONLINE_RUN_STATE_H_
#define VTE_TRAIN_ONLINE_RUN_STATE_H_

#include <ATen/core/Generator.h>
#include <google/protobuf/message.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/env/locomotion_env.h"
#include "vte/train/replay_buffer.h"
#include "vte/util/random.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {

struct OnlineRunState {
  int64_t step = 0;      // environment steps done
  int64_t episodes = 0;  // training episodes finished
  int64_t episode_length = 0;
  double episode_return = 0;  // of the unfinished episode
  double last_eval = std::nan("");
  double last_train = std::nan("");  // return of the last finished episode
  double wall_before = 0;  // training seconds spent by earlier processes

  // Counts one environment step of reward `reward`; when `episode_over`
  // (terminated or truncated) closes the episode (last_train, episodes) and
  // starts the next at zero. The caller resets the environment.
  void RecordStep(double reward, bool episode_over) {
    episode_return += reward;
    ++episode_length;
    ++step;
    if (!episode_over) return;
    last_train = episode_return;
    ++episodes;
    episode_return = 0;
    episode_length = 0;
  }
};

// The common fields of a checkpoint; `wall` is the training time so far.
vte::v1::TrainingCheckpoint CaptureRunState(const OnlineRunState& run,
                                            const Rng& rng, at::Generator& gen,
                                            const LocomotionEnv& env,
                                            double wall);

// The inverse of CaptureRunState (wall_before gets the stored wall time).
absl::Status RestoreRunState(const vte::v1::TrainingCheckpoint& ckpt,
                             OnlineRunState* run, Rng* rng, at::Generator& gen,
                             LocomotionEnv* env);

// Writes the checkpoint of `ckpt->step()`: agent.pt (by save_agent),
// replay.bin, and state.pbtxt, which is *ckpt completed with their digests
// and `config` as text; committed atomically, keeping the newest `keep`.
// Returns the final folder.
absl::StatusOr<std::string> WriteOnlineCheckpoint(
    const std::string& out_dir, vte::v1::TrainingCheckpoint* ckpt,
    absl::FunctionRef<absl::Status(const std::string& path)> save_agent,
    const ReplayBuffer& buffer, const google::protobuf::Message& config,
    int keep);

// Loads agent.pt (by load_agent) and replay.bin of the checkpoint `dir`.
absl::Status ReadOnlineCheckpointFiles(
    const std::string& dir,
    absl::FunctionRef<absl::Status(const std::string& path)> load_agent,
    ReplayBuffer* buffer);

// A milestone: the checkpoint in `ckpt_dir` (its state `ckpt`) without its
// replay buffer or simulator state, i.e. agent.pt, copies of the run-folder
// files in `run_files` (by base name; missing ones are skipped) and
// state.pbtxt listing the digests of all of them, replaced atomically as the
// folder `milestone_dir`. A few MB, so it can be committed; a fresh machine
// continues the run from it (a warm start, with an empty replay buffer).
absl::Status WriteMilestone(const std::string& ckpt_dir,
                            const std::string& milestone_dir,
                            vte::v1::TrainingCheckpoint ckpt,
                            const std::vector<std::string>& run_files = {});

// Restores a milestone's counters, both random streams and the training time
// so far from its state (read with ReadVerifiedCheckpoint); the episode in
// progress starts anew. The caller loads agent.pt and resets the environment.
void RestoreFromMilestone(const vte::v1::TrainingCheckpoint& ckpt,
                          OnlineRunState* run, Rng* rng, at::Generator& gen);

}  // namespace vte

#endif  // VTE_TRAIN_ONLINE_RUN_STATE_H_
