// Twin soft Q-functions Q1, Q2(x, a) evaluated together: each layer holds
// both critics' weights as one [2, in, out] tensor and runs one batched
// matmul (baddbmm), halving the operator count of two separate MLPs.
#ifndef VTE_NN_TWIN_CRITIC_H_
#define VTE_NN_TWIN_CRITIC_H_

#include <torch/torch.h>

#include <vector>

namespace vte {

// E independent linear layers applied to [E, B, in] -> [E, B, out].
class EnsembleLinearImpl : public torch::nn::Module {
 public:
  EnsembleLinearImpl(int64_t ensemble, int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::Tensor weight_;  // [E, in, out]
  torch::Tensor bias_;    // [E, 1, out]
};
TORCH_MODULE(EnsembleLinear);

class TwinCriticImpl : public torch::nn::Module {
 public:
  TwinCriticImpl(int64_t obs_dim, int64_t act_dim,
                 const std::vector<int64_t>& hidden);

  // Q1 and Q2 of (obs, act): [2, B, 1].
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& act);
  // min(Q1, Q2): [B, 1].
  torch::Tensor MinQ(const torch::Tensor& obs, const torch::Tensor& act);

 private:
  std::vector<EnsembleLinear> layers_;
};
TORCH_MODULE(TwinCritic);

// target <- (1 - tau) target + tau source, parameter by parameter.
void PolyakUpdate(torch::nn::Module& target, const torch::nn::Module& source,
                  double tau);
// target <- source (parameters and buffers).
void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source);

}  // namespace vte

#endif  // VTE_NN_TWIN_CRITIC_H_
