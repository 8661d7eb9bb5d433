#include "vte/nn/twin_critic.h"

#include <cmath>
#include <string>

namespace vte {

EnsembleLinearImpl::EnsembleLinearImpl(int64_t ensemble, int64_t in,
                                       int64_t out) {
  // the same U(-1/sqrt(in), 1/sqrt(in)) initialisation as torch::nn::Linear
  const double bound = 1.0 / std::sqrt(static_cast<double>(in));
  weight_ = register_parameter(
      "weight", torch::empty({ensemble, in, out}).uniform_(-bound, bound));
  bias_ = register_parameter(
      "bias", torch::empty({ensemble, 1, out}).uniform_(-bound, bound));
}

torch::Tensor EnsembleLinearImpl::forward(const torch::Tensor& x) {
  return torch::baddbmm(bias_, x, weight_);
}

TwinCriticImpl::TwinCriticImpl(int64_t obs_dim, int64_t act_dim,
                               const std::vector<int64_t>& hidden) {
  int64_t width = obs_dim + act_dim;
  for (size_t i = 0; i <= hidden.size(); ++i) {
    const int64_t out = i < hidden.size() ? hidden[i] : 1;
    layers_.push_back(register_module("layer" + std::to_string(i),
                                      EnsembleLinear(2, width, out)));
    width = out;
  }
}

torch::Tensor TwinCriticImpl::forward(const torch::Tensor& obs,
                                      const torch::Tensor& act) {
  auto x = torch::cat({obs, act}, -1).unsqueeze(0).expand({2, -1, -1});
  for (size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 < layers_.size()) x = torch::relu(x);
  }
  return x;
}

torch::Tensor TwinCriticImpl::MinQ(const torch::Tensor& obs,
                                   const torch::Tensor& act) {
  auto q = forward(obs, act);
  return torch::min(q[0], q[1]);
}

void PolyakUpdate(torch::nn::Module& target, const torch::nn::Module& source,
                  double tau) {
  torch::NoGradGuard no_grad;
  auto t = target.parameters();
  auto s = source.parameters();
  at::_foreach_mul_(t, 1.0 - tau);
  at::_foreach_add_(t, s, tau);
}

void HardUpdate(torch::nn::Module& target, const torch::nn::Module& source) {
  torch::NoGradGuard no_grad;
  auto t = target.parameters();
  auto s = source.parameters();
  for (size_t i = 0; i < t.size(); ++i) t[i].copy_(s[i]);
  auto tb = target.buffers();
  auto sb = source.buffers();
  for (size_t i = 0; i < tb.size(); ++i) tb[i].copy_(sb[i]);
}

}  // namespace vte
