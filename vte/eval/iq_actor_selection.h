// Model selection for a conditional IQ-Learn run that never reads the test
// demonstrations. IQ-Learn's online episodes are conditioned on the held-out
// demonstrations, and its periodic evaluation scores them, so choosing an
// intermediate actor by that score would tune on the test set. Instead every
// saved actor (actors/actor-<step>.pt, written with save_eval_actors) runs
// one deterministic episode conditioned on each validation demonstration:
// the last K training episodes of each level, on the run's own conditioning
// of them (conditioning.csv), with reset seeds from kValidationSeedBase
// (validation_score.h), the protocol `bc-policy --validation_demos` selects by.
// The actor with the lowest mean imitation error is kept.
#ifndef VTE_EVAL_IQ_ACTOR_SELECTION_H_
#define VTE_EVAL_IQ_ACTOR_SELECTION_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"

namespace vte {

struct IqActorSelectionOptions {
  std::string run_dir;
  int validation_demos_per_level = 10;
  int64_t every = 0;  // only actors whose step is a multiple; 0: all
  bool progress = false;
};

struct IqActorSelection {
  int64_t step = -1;
  double score = 0.0;  // mean validation imitation error (fraction)
  std::vector<std::pair<int64_t, double>> scores;  // every actor scored
};

// Scores the run's saved actors and writes <run>/actor_selection.csv
// (step, validation_error) and a copy of the chosen one as
// <run>/selected_policy.pt (for imitation-eval --actor and
// iq-learn-export --actor).
absl::StatusOr<IqActorSelection> SelectIqActor(
    const TrajectoryDataset& ds, const IqActorSelectionOptions& options);

}  // namespace vte

#endif  // VTE_EVAL_IQ_ACTOR_SELECTION_H_
