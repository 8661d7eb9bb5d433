// A bundle's Act as a ConditionalPolicy, for the evaluations that roll out
// the served policy (imitation error, perturbation study): deterministic
// actions, the raw embedding as the conditioning.
#ifndef VTE_BUNDLE_BUNDLE_POLICY_H_
#define VTE_BUNDLE_BUNDLE_POLICY_H_

#include "absl/status/status.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/serving/servable.h"

namespace vte {

// `bundle` and `first_error` must outlive the policy. An Act error is kept
// in *first_error (the first one) and answered with zero actions, so an
// episode batch runs to its end and the caller reports the error after it.
ConditionalPolicy BundleActPolicy(const Bundle& bundle,
                                  absl::Status* first_error);

}  // namespace vte

#endif  // VTE_BUNDLE_BUNDLE_POLICY_H_
