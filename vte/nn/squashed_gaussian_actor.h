// A tanh-squashed Gaussian policy pi(a | x): an MLP gives the mean and the
// log standard deviation (clamped to [-5, 2]) of a Gaussian whose samples go
// through tanh into [-1, 1], then onto the environment's action box
// (a = bias + scale * tanh(u), as CleanRL's action_scale / action_bias; the
// box is [-1, 1] unless SetActionBox says otherwise). Used by SAC, BC and,
// with the conditioning appended to x, by conditional IQ-Learn.
//
// The box is configuration, not a parameter: it is not saved with the
// module, so whoever loads an actor sets the box of the task it acts in.
#ifndef VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_
#define VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_

#include <torch/torch.h>

#include <vector>

namespace vte {

struct ActorOutput {
  torch::Tensor action;    // box(tanh(u)), u ~ N(mean, std)   [B, act]
  torch::Tensor log_prob;  // log pi(action | x)               [B, 1]
  torch::Tensor mean;      // box(tanh(mean)): the deterministic action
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
  // The same with the standard normal noise given ([B, act]), e.g. one
  // rank's rows of a global batch's draw; forward(x, gen) is this with
  // at::randn({B, act}, gen).
  ActorOutput ForwardWithNoise(const torch::Tensor& x,
                               const torch::Tensor& eps);
  // tanh(mean): the deterministic action only, cheaper.
  torch::Tensor Deterministic(const torch::Tensor& x);
  // The same for inference (serving): up to kRowByRowMaxRows rows through
  // ForwardRowByRow, 2x faster for one row, equal up to float rounding.
  torch::Tensor DeterministicInference(const torch::Tensor& x);
  // log pi(a | x) of given actions inside the box (for BC losses).
  torch::Tensor LogProb(const torch::Tensor& x, const torch::Tensor& action);

  // Maps the squashed output onto [low, high] (each of size act_dim, low <
  // high). Empty vectors restore [-1, 1]. Throws std::invalid_argument on
  // a wrong size or an empty interval.
  void SetActionBox(const std::vector<double>& low,
                    const std::vector<double>& high);
  bool unit_box() const { return !scale_.defined(); }

  int64_t in_dim() const { return in_dim_; }
  int64_t act_dim() const { return act_dim_; }

 private:
  std::pair<torch::Tensor, torch::Tensor> MeanLogStd(const torch::Tensor& x);
  // [-1, 1] -> the box, and back; identities for the unit box (so the
  // locomotion tasks' outputs stay bit-identical).
  torch::Tensor ToBox(const torch::Tensor& squashed) const;
  torch::Tensor FromBox(const torch::Tensor& action) const;

  int64_t in_dim_;
  int64_t act_dim_;
  torch::nn::Sequential net_{nullptr};
  torch::Tensor scale_, bias_;  // [act], undefined for the unit box
  double log_scale_sum_ = 0.0;  // sum log scale: the box's log-density shift
};
TORCH_MODULE(SquashedGaussianActor);

}  // namespace vte

#endif  // VTE_NN_SQUASHED_GAUSSIAN_ACTOR_H_
