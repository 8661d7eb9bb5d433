#include "vte/rl/off_policy_config.h"

#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"

namespace vte {

absl::Status BadConfigField(const std::string& message, const char* field,
                            const std::string& why) {
  return absl::InvalidArgumentError(
      absl::StrCat(message, ".", field, " ", why));
}

absl::Status ValidateOffPolicyConfig(const vte::v1::OffPolicyConfig& c,
                                     const std::string& message) {
  auto bad = [&message](const char* field, const std::string& why) {
    return BadConfigField(message, field, why);
  };
  if (auto id = CanonicalEnvId(c.env()); !id.ok())
    return bad("env", std::string(id.status().message()));
  if (c.total_steps() <= 0) return bad("total_steps", "must be positive");
  if (c.learning_starts() < 0) return bad("learning_starts", "must be >= 0");
  if (c.hidden_width() <= 0) return bad("hidden_width", "must be positive");
  if (c.hidden_layers() <= 0) return bad("hidden_layers", "must be positive");
  if (c.batch_size() <= 0) return bad("batch_size", "must be positive");
  if (!(c.actor_lr() > 0)) return bad("actor_lr", "must be positive");
  if (!(c.critic_lr() > 0)) return bad("critic_lr", "must be positive");
  if (!(c.gamma() > 0 && c.gamma() < 1))
    return bad("gamma", "must be in (0, 1)");
  if (!(c.tau() > 0 && c.tau() <= 1)) return bad("tau", "must be in (0, 1]");
  if (c.buffer_capacity() <= 0)
    return bad("buffer_capacity", "must be positive");
  if (!(c.updates_per_step() > 0))
    return bad("updates_per_step", "must be positive");
  if (c.eval_every() <= 0) return bad("eval_every", "must be positive");
  if (c.checkpoint_every() <= 0)
    return bad("checkpoint_every", "must be positive");
  if (c.keep_checkpoints() <= 0)
    return bad("keep_checkpoints", "must be positive");
  if (c.torch_threads() < 0) return bad("torch_threads", "must be >= 0");
  return absl::OkStatus();
}

void OffPolicyHyper::SetFrom(const vte::v1::OffPolicyConfig& c) {
  hidden_width = c.hidden_width();
  hidden_layers = c.hidden_layers();
  actor_lr = c.actor_lr();
  critic_lr = c.critic_lr();
  gamma = c.gamma();
  tau = c.tau();
}

}  // namespace vte
