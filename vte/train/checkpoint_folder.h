// The checkpoint folders of resumable training runs:
// out_dir/checkpoints/ckpt-<step>/ holds the run's tensors and a
// state.pbtxt (a bookkeeping proto with a `files` list of FileDigest) naming
// every other file with its size and FNV-1a digest. A folder is written as
// <name>.tmp and renamed when complete, so a kill -9 leaves either the whole
// folder or a .tmp that is ignored; a folder whose files do not match their
// digests (torn, corrupted) is skipped in favour of the previous one.
//
// Also the conversions of the generators and the simulation state a
// checkpoint must capture to continue bit-exactly.
#ifndef VTE_TRAIN_CHECKPOINT_FOLDER_H_
#define VTE_TRAIN_CHECKPOINT_FOLDER_H_

#include <ATen/core/Generator.h>
#include <google/protobuf/repeated_field.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "vte/env/locomotion_env.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {

using FileDigests = google::protobuf::RepeatedPtrField<vte::v1::FileDigest>;

// "<prefix>-<step, 10 digits><suffix>", e.g. "ckpt-0000001200": names that
// sort by step.
std::string StepName(const char* prefix, int64_t step, const char* suffix = "");

// Appends the size and digest of dir/name to `files`.
absl::Status AddFileDigest(const std::string& dir, const std::string& name,
                           FileDigests* files);
// DataLoss unless every listed file exists and matches (an empty list too).
absl::Status VerifyFileDigests(const std::string& dir,
                               const FileDigests& files);

// Reads dir/state.pbtxt into *state and verifies the files it lists.
template <typename State>
absl::Status ReadVerifiedCheckpoint(const std::string& dir, State* state) {
  VTE_ASSIGN_OR_RETURN(*state, ReadTextProto<State>(dir + "/state.pbtxt"));
  return VerifyFileDigests(dir, state->files());
}

// Complete (non-.tmp) folders out_dir/checkpoints/ckpt-*, newest first.
std::vector<std::string> CheckpointDirsNewestFirst(const std::string& out_dir);

// The newest checkpoint folder that verifies, with its state; torn ones are
// reported on stderr and skipped. NotFound if none.
template <typename State>
absl::StatusOr<std::string> NewestValidCheckpoint(const std::string& out_dir,
                                                  State* state) {
  for (const std::string& dir : CheckpointDirsNewestFirst(out_dir)) {
    const absl::Status s = ReadVerifiedCheckpoint(dir, state);
    if (s.ok()) return dir;
    std::fprintf(stderr, "skipping torn checkpoint: %s\n",
                 std::string(s.message()).c_str());
  }
  return absl::NotFoundError(
      absl::StrCat("no complete checkpoint under ", out_dir));
}

// out_dir/checkpoints/ckpt-<step>: where the checkpoint of `step` goes.
std::string CheckpointDir(const std::string& out_dir, int64_t step);
// Creates an empty CheckpointDir(...) + ".tmp" (removing a leftover one)
// and returns it; the caller writes the tensors there.
absl::StatusOr<std::string> BeginCheckpoint(const std::string& out_dir,
                                            int64_t step);
// Renames the .tmp folder of `step` to its final name (replacing an older
// folder of that step), then keeps only the newest `keep` checkpoints.
absl::StatusOr<std::string> FinishCheckpoint(const std::string& out_dir,
                                             int64_t step, int keep);
// Writes `state` (its `files` filled by AddFileDigest) as state.pbtxt into
// the .tmp folder of `step`, then FinishCheckpoint. Returns the final folder.
template <typename State>
absl::StatusOr<std::string> CommitCheckpoint(const std::string& out_dir,
                                             int64_t step, const State& state,
                                             int keep) {
  VTE_RETURN_IF_ERROR(
      WriteTextProto(CheckpointDir(out_dir, step) + ".tmp/state.pbtxt", state));
  return FinishCheckpoint(out_dir, step, keep);
}

// FailedPrecondition when `out_dir` already holds a checkpoint and the
// caller did not ask to resume: a new run never overwrites an old one.
absl::Status RefuseToOverwrite(const std::string& out_dir, bool has_checkpoint,
                               bool resume);

// Generator states for checkpoints.
void ToProto(const Rng::State& s, vte::v1::RngState* p);
Rng::State FromProto(const vte::v1::RngState& p);
std::string GeneratorState(at::Generator& gen);
void SetGeneratorState(at::Generator& gen, const std::string& bytes);

// A training environment mid-episode.
void ToProto(const LocomotionEnv::SimState& s, vte::v1::EnvState* p);
LocomotionEnv::SimState FromProto(const vte::v1::EnvState& p);

}  // namespace vte

#endif  // VTE_TRAIN_CHECKPOINT_FOLDER_H_
