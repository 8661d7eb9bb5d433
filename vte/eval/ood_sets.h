// The out-of-distribution episode sets a bundle's OOD score is measured on
// (vte/eval/ood_evaluation.h, docs/search_ood_streaming.md):
//   random_policy    uniform random actions in the bundle's environment
//   sac_checkpoint   a SAC actor between or beyond the training levels
//   perturbed_mass   the level policies in the environment with every body's
//                    mass and inertia scaled
//
// Two steps, so that every input file is read before the first episode is
// rolled out: LoadOodSetSources reads the policies and builds the
// environments, RollOutOodSets runs them. Not thread-safe; a source is used
// once.
#ifndef VTE_EVAL_OOD_SETS_H_
#define VTE_EVAL_OOD_SETS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/env.h"
#include "vte/eval/ood_evaluation.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct OodSetOptions {
  // Episodes of each set; the perturbed set splits them over the levels
  // (at least one per level).
  int episodes = 30;
  // Reset seed of each set's first episode.
  uint64_t seed = 0;
  // A SAC actor file (actor.pt or a run's actors/actor-*.pt) and its
  // widths; empty: no sac_checkpoint set.
  std::string sac_actor;
  int sac_hidden_layers = 2;
  int sac_hidden_width = 256;
  // The level policies folder (<dir>/<level>/{actor.pt,manifest.pbtxt}, one
  // per level of the manifest); empty: no perturbed_mass set.
  std::string level_policies;
  // Body mass (and inertia) factor of the perturbed environment.
  double mass_scale = 1.5;
};

// One set's policies and environment, loaded but not rolled out yet.
struct OodSetSource {
  struct Rollout {
    StepPolicy policy;
    int episodes = 0;
    uint64_t seed = 0;        // of the first episode
    std::string policy_name;  // EpisodeInfo.policy of its episodes
  };
  std::string name;
  // The report's description of the set, from its rolled-out episodes.
  std::function<std::string(const TrajectoryDataset&)> describe;
  // Null: the bundle's own environment.
  std::unique_ptr<Env> env;
  std::vector<Rollout> rollouts;
};

// The sets `options` asks for, in the order above, for a bundle with
// `manifest`. Errors: the SAC actor, a level policy or the perturbed
// environment cannot be loaded (the message names the file or the factor).
absl::StatusOr<std::vector<OodSetSource>> LoadOodSetSources(
    const vte::v1::ModelManifest& manifest, const OodSetOptions& options);

// Rolls out every source (those without an environment of their own share
// one instance of `env_id`), each into a set whose episodes carry `attrs`.
// Errors: the environment cannot be made or a step fails.
absl::StatusOr<std::vector<OodSet>> RollOutOodSets(
    const std::string& env_id, std::vector<OodSetSource> sources,
    const DatasetAttributes& attrs);

}  // namespace vte

#endif  // VTE_EVAL_OOD_SETS_H_
