// The default folders of the tree, the one place every vte-trainer and
// vte-server default names them from. Paths are relative to the repository
// root the tools run from (the scripts cd there); each command's flag
// overrides its default.
//
//   models/                        the model repository: exactly what
//                                  models/models.pbtxt serves
//   artifacts/baselines/           the baselines' bundles, evaluated beside
//                                  the served models but never served
//   artifacts/level-policies/      the SAC level policies of the datasets
//   artifacts/milestones/{sac,iq,pipeline}/
//                                  committed training milestones
//
// Thread safety: constants; DefaultRunsDir reads the environment.
#ifndef VTE_UTIL_ARTIFACT_PATHS_H_
#define VTE_UTIL_ARTIFACT_PATHS_H_

#include <cstdlib>
#include <string>

namespace vte {

// <name>/<version>/ bundles that vte-server serves (its default
// --model_repository, and the image's models/).
inline constexpr char kModelRepositoryDir[] = "models";

// <env>-<baseline>/<version>/ bundles of VTE-MLP, skill pooling, GCPC and
// GCPC-NR: `vte-trainer pipeline --baseline` exports here and `vte-trainer
// eval` looks here for a name the model repository does not have.
inline constexpr char kBaselinesDir[] = "artifacts/baselines";

// <env>/<level>/{actor.pt,manifest.pbtxt}: the policies the datasets are
// collected with (vte-trainer pick-levels, collect, ood-eval).
inline constexpr char kLevelPoliciesDir[] = "artifacts/level-policies";

// The stores of `vte-trainer milestone` (vte/train/milestone_store.h), one
// <name>/ folder per milestone.
inline constexpr char kSacMilestonesDir[] = "artifacts/milestones/sac";
inline constexpr char kIqMilestonesDir[] = "artifacts/milestones/iq";
inline constexpr char kPipelineMilestonesDir[] =
    "artifacts/milestones/pipeline";

// The folder of the training runs, outside the tree: $VTE_RUNS when set,
// else $HOME/vte-runs, else ./vte-runs.
inline std::string DefaultRunsDir() {
  if (const char* runs = std::getenv("VTE_RUNS"); runs != nullptr && *runs)
    return runs;
  const char* home = std::getenv("HOME");
  return std::string(home != nullptr && *home ? home : ".") + "/vte-runs";
}

}  // namespace vte

#endif  // VTE_UTIL_ARTIFACT_PATHS_H_
