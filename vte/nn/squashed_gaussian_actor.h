// A tanh-squashed Gaussian policy pi(a | x): an MLP gives the mean and the
// log standard deviation (clamped to [-5, 2]) of a Gaussian whose samples go
// through tanh into the action box [-1, 1]. Used by SAC and, with the
// conditioning appended to x, by conditional IQ-Learn.
#ifndef VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_
#define VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_

#include <torch/torch.h>

#include <vector>

namespace vte {

struct ActorOutput {
  torch::Tensor action;    // tanh(u), u ~ N(mean, std)   [B, act]
  torch::Tensor log_prob;  // log pi(action | x)          [B, 1]
  torch::Tensor mean;      // tanh(mean): the deterministic action [B, act]
};

class SquashedGaussianActorImpl : public torch::nn::Module {
 public:
  static constexpr double kLogStdMin = -5.0;
  static constexpr double kLogStdMax = 2.0;

  SquashedGaussianActorImpl(int64_t in_dim, int64_t act_dim,
                            const std::vector<int64_t>& hidden);

  // Reparameterised sample (gradients flow through `action`), drawing noise
  // from `gen` (nullopt = the default generator).
  ActorOutput forward(const torch::Tensor& x,
                      c10::optional<at::Generator> gen = c10::nullopt);
  // tanh(mean): the deterministic action only, cheaper.
  torch::Tensor Deterministic(const torch::Tensor& x);
  // The same for inference (serving): up to kRowByRowMaxRows rows through
  // ForwardRowByRow, 2x faster for one row, equal up to float rounding.
  torch::Tensor DeterministicInference(const torch::Tensor& x);
  // log pi(a | x) of given actions in (-1, 1) (for BC losses).
  torch::Tensor LogProb(const torch::Tensor& x, const torch::Tensor& action);

  int64_t in_dim() const { return in_dim_; }
  int64_t act_dim() const { return act_dim_; }

 private:
  std::pair<torch::Tensor, torch::Tensor> MeanLogStd(const torch::Tensor& x);

  int64_t in_dim_;
  int64_t act_dim_;
  torch::nn::Sequential net_{nullptr};
};
TORCH_MODULE(SquashedGaussianActor);

}  // namespace vte

#endif  // VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_
