// Training milestones committed to the tree, so that a fresh machine
// continues a long run instead of starting over (`vte-trainer milestone`).
// A milestone is the folder <store>/<name>/, copied from the run folder
// <runs>/<run>/ (runs: $VTE_RUNS, see vte/util/artifact_paths.h):
//
//   kind      run folder       name               what is kept
//   sac       sac_<name>       hopper,            milestone/agent.pt and
//                              walker2d_seed2     state.pbtxt, eval.csv,
//                                                 config.pbtxt,
//                                                 learning_curve.svg (if
//                                                 any), and the evaluated
//                                                 actors/actor-<step>.pt
//                                                 near a level target
//   iq        iq_<env>         <env>.vte          the run's milestone/ as
//             iq_mlp_<env>     <env>.vte-mlp      it is (networks without
//             iq_known_<env>   <env>.known-abl    replay buffer, run files)
//   pipeline  pipeline_<env>   <env>              pipeline.pbtxt; per stage
//                                                 folder its files, and for a
//                                                 stage pipeline.pbtxt does
//                                                 not list as finished its
//                                                 newest checkpoint
//
// SAC actors kept: an evaluation's actor stays when its sample_return_mean
// in eval.csv is within 25 % (of the target's magnitude) of a level target
// of the run's environment: the paper's dataset returns per level
// (configs/paper_numbers.pbtxt, vte/report/paper_numbers.h; the environment
// is the name up to its first '_', so walker2d_seed2 is walker2d). For a
// task the paper gives no level returns for (Pusher, HumanoidStandup), the
// targets are 1/4, 1/2 and 1 of the way from the lowest to the best
// sample_return_mean of eval.csv (those datasets take low and medium at about
// 1/4 and 1/2 of the way from random to expert). Actors stored by an earlier
// save are kept too: a warm-started run only evaluates later, better actors,
// so the low and medium candidates exist only in the store.
//
// Every milestone is replaced atomically: built as <name>.tmp, the stored
// folder renamed to <name>.old, the new one renamed into place, then
// <name>.old removed. An error leaves the stored milestone as it was (and
// removes <name>.tmp); a save killed between the two renames is undone by
// the next call on that store (<name>.old renamed back).
//
// Thread safety: none; one process at a time per store.
#ifndef VTE_TRAIN_MILESTONE_STORE_H_
#define VTE_TRAIN_MILESTONE_STORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/v1/paper_numbers.pb.h"

namespace vte {

enum class MilestoneKind { kSac, kIq, kPipeline };

// "sac", "iq" or "pipeline"; InvalidArgument listing them otherwise.
absl::StatusOr<MilestoneKind> ParseMilestoneKind(absl::string_view text);
const char* MilestoneKindName(MilestoneKind kind);

// The kind's store folder in the tree (vte/util/artifact_paths.h).
const char* DefaultMilestoneStore(MilestoneKind kind);

// The run folder (a base name under runs) a milestone is saved from and
// restored to, e.g. (kIq, "hopper.vte-mlp") -> "iq_mlp_hopper";
// InvalidArgument for a name that is not one of the kind (table above) or
// not a single path component.
absl::StatusOr<std::string> RunFolderFor(MilestoneKind kind,
                                         absl::string_view name);

// The inverse: the milestone name of a run folder's base name, e.g.
// (kIq, "iq_known_hopper") -> "hopper.known-abl"; InvalidArgument when the
// folder is not a run of the kind.
absl::StatusOr<std::string> MilestoneNameFor(MilestoneKind kind,
                                             absl::string_view run_folder);

// The level returns SAC actors are kept near (see above): the paper's for
// `env_id` when `paper` has them, else 1/4, 1/2 and 1 of the way from the
// lowest to the best of `returns`; empty when neither gives any.
std::vector<double> SacActorTargets(const vte::v1::PaperNumbers* paper,
                                    absl::string_view env_id,
                                    const std::vector<double>& returns);

// Whether `value` is within 25 % of |target| of one of `targets`.
bool NearLevelTarget(double value, const std::vector<double>& targets);

struct MilestoneSaveOptions {
  MilestoneKind kind = MilestoneKind::kSac;
  std::string runs_dir;   // the run folders
  std::string store_dir;  // the milestones: <store_dir>/<name>/
  // The milestone names to save; empty: every run folder of the kind.
  std::vector<std::string> names;
  // SAC: the paper's figures with the level returns (may be null: every
  // environment then takes the eval.csv rule).
  const vte::v1::PaperNumbers* paper_numbers = nullptr;
};

// A stored milestone.
struct MilestoneInfo {
  MilestoneKind kind = MilestoneKind::kSac;
  std::string name;
  std::string dir;
  int64_t step = -1;        // sac, iq: the step of state.pbtxt; pipeline: -1
  int64_t bytes = 0;        // of every file in the folder
  int actors = 0;           // sac: actors/*.pt kept
  int finished_stages = 0;  // pipeline: stages pipeline.pbtxt lists
};

struct MilestoneSaveResult {
  std::vector<MilestoneInfo> saved;  // in run-folder order
  // One line per run that was not saved and why (no milestone written yet,
  // no run folder of a requested name).
  std::vector<std::string> skipped;
};

// Saves the milestone of every selected run, stopping at the first error
// (earlier runs stay saved; the failing one's stored milestone is
// untouched). The error names the run folder or file.
absl::StatusOr<MilestoneSaveResult> SaveMilestones(
    const MilestoneSaveOptions& options);

// The milestones in `store_dir`, by name; an absent store holds none.
absl::StatusOr<std::vector<MilestoneInfo>> ListMilestones(
    MilestoneKind kind, const std::string& store_dir);

struct MilestoneRestore {
  // sac, iq: the stored milestone folder (absolute) to give the training
  // command as --warm_start; `vte-trainer sac` and `iq-learn` continue from
  // it only when their --out holds no complete checkpoint. Empty when none
  // is stored, and for pipeline.
  std::string warm_start;
  // pipeline: the run folder the milestone was copied to (absolute); empty
  // when nothing was copied.
  std::string restored_run;
  // One line saying what happened.
  std::string message;
};

// Makes the stored milestone `name` available to its run under `runs_dir`:
// sac and iq warm-start from the store in place (nothing is copied); a
// pipeline milestone is copied (atomically) to <runs_dir>/pipeline_<env>
// when that folder does not exist yet, so `vte-trainer pipeline` resumes
// it. No stored milestone is not an error (message says so).
absl::StatusOr<MilestoneRestore> RestoreMilestone(MilestoneKind kind,
                                                  const std::string& name,
                                                  const std::string& store_dir,
                                                  const std::string& runs_dir);

}  // namespace vte

#endif  // VTE_TRAIN_MILESTONE_STORE_H_
