#include "vte/rollout/validation_score.h"

#include <torch/torch.h>

#include "vte/util/status_macros.h"

namespace vte {

absl::StatusOr<double> ValidationImitationError(
    const std::string& env_id, const std::vector<Demonstration>& demos,
    int num_levels, const ObsStandardizer& standardize,
    SquashedGaussianActor& actor) {
  const ConditionalPolicy act = [&](const torch::Tensor& obs,
                                    const torch::Tensor& c) {
    torch::NoGradGuard no_grad;
    return actor->Deterministic(torch::cat({standardize.Apply(obs), c}, -1));
  };
  VTE_ASSIGN_OR_RETURN(const ImitationResult r,
                       EvaluateImitation(env_id, demos, 1, kValidationSeedBase,
                                         num_levels, act));
  return r.overall.error_mean;
}

}  // namespace vte
