// The score both model selections rank by (bc-policy --validation_demos
// choosing a cloning length, iq-select choosing an IQ-Learn actor): the mean
// imitation error of one deterministic episode of the actor per validation
// demonstration (training episodes held out for it, never the test ones),
// observations standardised as the actor was trained on them.
#ifndef VTE_ROLLOUT_VALIDATION_SCORE_H_
#define VTE_ROLLOUT_VALIDATION_SCORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/train/obs_standardizer.h"

namespace vte {

// Reset seeds of the validation episodes: apart from the collection's
// (small) and the test protocol's (3e9 + ...).
inline constexpr uint64_t kValidationSeedBase = 7'000'000'000ULL;

// The actor's input is concat(standardised observation, demo.cond).
absl::StatusOr<double> ValidationImitationError(
    const std::string& env_id, const std::vector<Demonstration>& demos,
    int num_levels, const ObsStandardizer& standardize,
    SquashedGaussianActor& actor);

}  // namespace vte

#endif  // VTE_ROLLOUT_VALIDATION_SCORE_H_
