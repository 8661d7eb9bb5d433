// What every off-policy training config shares (vte.v1.OffPolicyConfig, the
// `off_policy` block of SacConfig and IqLearnConfig): its validation, and
// the network and optimiser settings both algorithms read from it. Each
// algorithm's validator and hyper-parameters add their own fields.
#ifndef VTE_RL_OFF_POLICY_CONFIG_H_
#define VTE_RL_OFF_POLICY_CONFIG_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "vte/v1/off_policy_config.pb.h"

namespace vte {

// The settings SacHyper and IqLearnHyper share (each sets its own defaults).
struct OffPolicyHyper {
  int64_t hidden_width = 256;
  int hidden_layers = 2;
  double actor_lr = 3e-4, critic_lr = 3e-4;
  double gamma = 0.99, tau = 0.005;
  // Copies the fields above from an `off_policy` block.
  void SetFrom(const vte::v1::OffPolicyConfig& c);
};

// InvalidArgument "<message>.<field> <why>", the form every validator uses.
absl::Status BadConfigField(const std::string& message, const char* field,
                            const std::string& why);

// OK, or InvalidArgument naming the first bad field as
// "<message>.<field> ..." (message e.g. "SacConfig.off_policy"): an unknown
// task, a non-positive budget, size, rate or period, gamma outside (0, 1),
// tau outside (0, 1].
absl::Status ValidateOffPolicyConfig(const vte::v1::OffPolicyConfig& c,
                                     const std::string& message);

}  // namespace vte

#endif  // VTE_RL_OFF_POLICY_CONFIG_H_
