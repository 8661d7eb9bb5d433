// Soft Actor-Critic (Haarnoja et al. 2018, with automatic entropy tuning):
// the networks and one gradient update, in the paper's terms. The training
// loop around it lives in sac_training.h.
#ifndef VTE_RL_SAC_H_
#define VTE_RL_SAC_H_

#include <torch/torch.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/dist/data_parallel.h"
#include "vte/nn/flat_adam.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/nn/twin_critic.h"
#include "vte/rl/off_policy_config.h"
#include "vte/train/replay_buffer.h"
#include "vte/v1/sac_config.pb.h"

namespace vte {

struct SacUpdateMetrics {
  double critic_loss = 0.0;
  double actor_loss = 0.0;  // of the last actor update (0 if none ran)
  double alpha = 0.0;
  double entropy = 0.0;  // -mean log pi of the last actor update
  double q_mean = 0.0;
};

// The hyper-parameters of the update, read from a SacConfig.
struct SacHyper : OffPolicyHyper {
  double alpha_lr = 3e-4;
  int policy_frequency = 1;
  bool autotune_alpha = true;
  double init_alpha = 1.0;
  double target_entropy_scale = 1.0;
  static SacHyper FromConfig(const vte::v1::SacConfig& c);
};

class Sac {
 public:
  Sac(int obs_dim, int act_dim, const SacHyper& hyper);

  // One critic update on `batch`; every `policy_frequency`-th call also runs
  // `policy_frequency` actor (and temperature) updates. Then Polyak-averages
  // the target critics. Data-parallel (ShareAcross): `batch` is the global
  // batch, the same on every rank; a rank computes its shard of it and the
  // metrics are the global batch's. Errors: a failed collective
  // (Unavailable naming the ranks that stopped); none in one process.
  absl::StatusOr<SacUpdateMetrics> Update(const ReplayBatch& batch,
                                          at::Generator& gen);

  // Data-parallel updates over `group` (vte/dist): every rank holds the same
  // replay buffer and generator states (the same environment steps, seeds
  // and actions), draws the same global batches and noise, and computes its
  // shard of each update; the gradients are averaged, so the networks and
  // the temperature stay identical on every rank and equal, up to float
  // sums in another order, to one process's. Broadcasts rank 0's networks
  // and temperature first: call it after Load and before the first Update.
  // Nothing at world size 1.
  absl::Status ShareAcross(ProcessGroup* group);
  int world_size() const { return actor_dp_->world_size(); }
  // Seconds spent waiting for the gradient all-reduces after the backward
  // passes, over all updates (0 in one process).
  double gradient_wait_seconds() const {
    return actor_dp_->wait_seconds() + critic_dp_->wait_seconds();
  }
  // Bytes of the actor's and the critics' gradients (all-reduced per update
  // when shared).
  int64_t gradient_bytes() const {
    return actor_dp_->gradient_bytes() + critic_dp_->gradient_bytes();
  }

  // Actions for a batch of observations: sampled (exploration, collection)
  // or the tanh of the mean (evaluation).
  torch::Tensor Act(const torch::Tensor& obs, bool deterministic,
                    at::Generator& gen);

  double alpha() const;
  double target_entropy() const { return target_entropy_; }
  int64_t updates() const { return updates_; }
  SquashedGaussianActor& actor() { return actor_; }
  TwinCritic& critic() { return critic_; }

  // Everything needed to continue training bit-exactly: networks, target
  // networks, optimiser moments, log alpha, update counter.
  absl::Status Save(const std::string& path) const;
  absl::Status Load(const std::string& path);

 private:
  SacHyper hyper_;
  double target_entropy_;
  SquashedGaussianActor actor_;
  TwinCritic critic_;
  TwinCritic critic_target_;
  torch::Tensor log_alpha_;
  std::unique_ptr<FlatAdam> actor_opt_, critic_opt_, alpha_opt_;
  std::vector<torch::Tensor> actor_params_, critic_params_;
  int64_t updates_ = 0;
  // the gradients' reducers (local until ShareAcross)
  std::unique_ptr<DataParallel> actor_dp_, critic_dp_;
};

// ALGO: the SAC policy objective E[alpha log pi(a|x) - min Q(x, a)] with a
// the reparameterised sample of noise `eps` [B, act]; and the log pi of the
// sampled actions.
struct ActorObjective {
  torch::Tensor loss;
  torch::Tensor log_prob;  // [B, 1]
};
ActorObjective SacActorObjective(SquashedGaussianActor& actor,
                                 TwinCritic& critic, const torch::Tensor& obs,
                                 const torch::Tensor& eps, double alpha);

// Saves / loads only the actor (the shipped policy checkpoints).
absl::Status SaveActor(SquashedGaussianActor& actor, const std::string& path);
absl::StatusOr<SquashedGaussianActor> LoadActor(const std::string& path,
                                                int64_t in_dim, int64_t act_dim,
                                                int hidden_layers,
                                                int64_t hidden_width);

}  // namespace vte

#endif  // VTE_RL_SAC_H_
