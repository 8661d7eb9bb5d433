// Conditional IQ-Learn (Garg et al. 2021, inverse soft-Q learning with the
// chi^2-regularised objective, phi = identity) as VTE uses it for imitation
// (docs/method.md section 5): the actor pi(a | x, c) and the twin critic
// Q(x, a | c) both take the conditioning vector c concatenated to the
// observation; c is a demonstration's z-scored embedding (or, for Known-Abl,
// its one-hot level). The critic learns a Q-function whose implicit reward
// r = Q(s, a) - gamma (1 - d) V'(s') is high on expert transitions; the
// actor is the SAC policy of that Q at a fixed temperature. The training
// loop around it lives in iq_learn_training.h.
#ifndef VTE_RL_IQ_LEARN_H_
#define VTE_RL_IQ_LEARN_H_

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/dist/data_parallel.h"
#include "vte/nn/flat_adam.h"
#include "vte/nn/squashed_gaussian_actor.h"
#include "vte/nn/twin_critic.h"
#include "vte/rl/off_policy_config.h"
#include "vte/train/replay_buffer.h"
#include "vte/v1/iq_learn_config.pb.h"

namespace vte {

// The second term of the critic loss (IqLearnConfig.CriticLoss).
enum class IqValueTerm {
  kV0,     // (1 - gamma) E_expert[V(s)], expert states as initial states
  kValue,  // E_{policy + expert}[V(s) - gamma (1 - d) V'(s')]
};

// The loss and its three terms (scalars; `total` carries the gradient).
struct IqLossTerms {
  torch::Tensor total;
  torch::Tensor expert;  // -E_expert[Q(s, a) - gamma (1 - d) V'(s')]
  torch::Tensor value;   // the IqValueTerm
  torch::Tensor chi2;    // 1/(4 alpha) E_{policy + expert}[(Q - y)^2]
};

// ALGO: the IQ-Learn critic loss on N transitions, `is_expert` [N, 1] (1 for
// expert rows, 0 for policy rows). q is Q(s, a), [N, 1] for one critic or
// [2, N, 1] for both (each term is then averaged over the two); v = V(s) and
// next_v = V'(s') (from the target critic) are [N, 1]; terminated [N, 1] is 1
// where the MDP ended (no bootstrap).
// With `global` the N rows are one rank's shard of a larger batch, and every
// mean divides by the global batch's counts: the terms are this rank's
// shares, which summed over the ranks are the global batch's terms.
struct IqBatchCounts {
  double rows = 0;         // policy + expert rows of the global batch
  double expert_rows = 0;  // its expert rows
};
IqLossTerms IqCriticLoss(const torch::Tensor& q, const torch::Tensor& v,
                         const torch::Tensor& next_v,
                         const torch::Tensor& terminated,
                         const torch::Tensor& is_expert, IqValueTerm value_term,
                         double gamma, double regularizer_alpha,
                         const IqBatchCounts* global = nullptr);

struct IqLearnHyper : OffPolicyHyper {
  IqLearnHyper() { actor_lr = critic_lr = 3e-5; }
  double temperature = 1e-12;
  IqValueTerm value_term = IqValueTerm::kV0;
  double regularizer_alpha = 0.5;
  int actor_update_frequency = 1;
  static IqLearnHyper FromConfig(const vte::v1::IqLearnConfig& c);
};

struct IqUpdateMetrics {
  double critic_loss = 0.0;
  double expert_term = 0.0, value_term = 0.0, chi2_term = 0.0;
  double actor_loss = 0.0;  // of the last actor update (0 if none ran)
  double entropy = 0.0;     // -mean log pi of the last actor update
  double q_expert = 0.0, q_policy = 0.0;  // mean Q on each half of the batch
  // mean implicit reward Q(s, a) - gamma (1 - d) V'(s') on each half
  double reward_expert = 0.0, reward_policy = 0.0;
};

class IqLearn {
 public:
  IqLearn(int obs_dim, int cond_dim, int act_dim, const IqLearnHyper& hyper);

  // One critic update on the online batch and the expert batch together
  // (both with `cond`), an actor update on their states every
  // `actor_update_frequency`-th call, then the target critic's Polyak step.
  // Data-parallel (ShareAcross): both batches are the global ones, the same
  // on every rank; a rank computes its shard of each and the metrics are the
  // global batch's. Errors: a failed collective (Unavailable naming the
  // ranks that stopped); none in one process.
  absl::StatusOr<IqUpdateMetrics> Update(const ReplayBatch& policy,
                                         const ReplayBatch& expert,
                                         at::Generator& gen);

  // Data-parallel updates over `group`, as Sac::ShareAcross: every rank
  // holds the same buffers and generator states and computes its shard of
  // every update, the gradients averaged. Broadcasts rank 0's networks
  // first: call it after Load and before the first Update. Nothing at
  // world size 1.
  absl::Status ShareAcross(ProcessGroup* group);
  int world_size() const { return actor_dp_->world_size(); }

  // Actions for observations [N, obs_dim] under conditioning [N, cond_dim]:
  // sampled, or the tanh of the mean.
  torch::Tensor Act(const torch::Tensor& obs, const torch::Tensor& cond,
                    bool deterministic, at::Generator& gen);

  int64_t updates() const { return updates_; }
  int obs_dim() const { return obs_dim_; }
  int cond_dim() const { return cond_dim_; }
  SquashedGaussianActor& actor() { return actor_; }
  TwinCritic& critic() { return critic_; }

  // Everything needed to continue training bit-exactly: networks, target
  // critic, optimiser moments, update counter.
  absl::Status Save(const std::string& path) const;
  absl::Status Load(const std::string& path);

 private:
  IqLearnHyper hyper_;
  int obs_dim_, cond_dim_;
  SquashedGaussianActor actor_;
  TwinCritic critic_;
  TwinCritic critic_target_;
  std::unique_ptr<FlatAdam> actor_opt_, critic_opt_;
  std::vector<torch::Tensor> actor_params_;
  torch::Tensor is_expert_;  // [policy B + expert B, 1], cached per shape
  int64_t updates_ = 0;
  // the gradients' reducers (local until ShareAcross)
  std::unique_ptr<DataParallel> actor_dp_, critic_dp_;
};

}  // namespace vte

#endif  // VTE_RL_IQ_LEARN_H_
