#include "vte/nn/squashed_gaussian_actor.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "vte/nn/mlp.h"

namespace vte {
namespace {
const double kLogSqrt2Pi = 0.5 * std::log(2.0 * M_PI);
}

SquashedGaussianActorImpl::SquashedGaussianActorImpl(
    int64_t in_dim, int64_t act_dim, const std::vector<int64_t>& hidden)
    : in_dim_(in_dim), act_dim_(act_dim) {
  net_ = register_module("net", MakeMlp(in_dim, hidden, 2 * act_dim));
}

std::pair<torch::Tensor, torch::Tensor> SquashedGaussianActorImpl::MeanLogStd(
    const torch::Tensor& x) {
  auto out = net_->forward(x);
  auto chunks = out.chunk(2, /*dim=*/-1);
  return {chunks[0], chunks[1].clamp(kLogStdMin, kLogStdMax)};
}

ActorOutput SquashedGaussianActorImpl::forward(
    const torch::Tensor& x, c10::optional<at::Generator> gen) {
  auto [mean, log_std] = MeanLogStd(x);
  auto std = log_std.exp();
  auto eps = at::randn(mean.sizes(), gen, mean.options());
  auto u = mean + std * eps;
  auto action = torch::tanh(u);
  // log N(u; mean, std) - sum log(1 - tanh(u)^2), the latter in the stable
  // form 2 (log 2 - u - softplus(-2u))
  auto log_normal = -0.5 * eps.pow(2) - log_std - kLogSqrt2Pi;
  auto log_det = 2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u));
  auto log_prob = (log_normal - log_det).sum(-1, /*keepdim=*/true);
  if (!unit_box()) log_prob = log_prob - log_scale_sum_;
  return {ToBox(action), log_prob, ToBox(torch::tanh(mean))};
}

torch::Tensor SquashedGaussianActorImpl::Deterministic(const torch::Tensor& x) {
  return ToBox(torch::tanh(MeanLogStd(x).first));
}

torch::Tensor SquashedGaussianActorImpl::DeterministicInference(
    const torch::Tensor& x) {
  if (x.dim() != 2 || x.size(0) > kRowByRowMaxRows) return Deterministic(x);
  return ToBox(torch::tanh(ForwardRowByRow(net_, x).narrow(-1, 0, act_dim_)));
}

torch::Tensor SquashedGaussianActorImpl::LogProb(const torch::Tensor& x,
                                                 const torch::Tensor& action) {
  auto [mean, log_std] = MeanLogStd(x);
  const double eps = 1e-6;
  auto a = FromBox(action).clamp(-1.0 + eps, 1.0 - eps);
  auto u = torch::atanh(a);
  auto z = (u - mean) * (-log_std).exp();
  auto log_normal = -0.5 * z.pow(2) - log_std - kLogSqrt2Pi;
  auto log_det = 2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u));
  auto log_prob = (log_normal - log_det).sum(-1, /*keepdim=*/true);
  return unit_box() ? log_prob : log_prob - log_scale_sum_;
}

void SquashedGaussianActorImpl::SetActionBox(const std::vector<double>& low,
                                             const std::vector<double>& high) {
  if (low.empty() && high.empty()) {
    scale_ = bias_ = torch::Tensor();
    log_scale_sum_ = 0.0;
    return;
  }
  if (static_cast<int64_t>(low.size()) != act_dim_ ||
      static_cast<int64_t>(high.size()) != act_dim_) {
    throw std::invalid_argument(
        "SetActionBox: need " + std::to_string(act_dim_) + " bounds, got " +
        std::to_string(low.size()) + " and " + std::to_string(high.size()));
  }
  std::vector<float> scale(act_dim_), bias(act_dim_);
  bool unit = true;
  log_scale_sum_ = 0.0;
  for (int64_t i = 0; i < act_dim_; ++i) {
    if (!(high[i] > low[i])) {
      throw std::invalid_argument("SetActionBox: entry " + std::to_string(i) +
                                  " has an empty interval");
    }
    scale[i] = static_cast<float>(0.5 * (high[i] - low[i]));
    bias[i] = static_cast<float>(0.5 * (high[i] + low[i]));
    unit = unit && scale[i] == 1.0f && bias[i] == 0.0f;
    log_scale_sum_ += std::log(0.5 * (high[i] - low[i]));
  }
  if (unit) return SetActionBox({}, {});
  scale_ = torch::tensor(scale);
  bias_ = torch::tensor(bias);
}

torch::Tensor SquashedGaussianActorImpl::ToBox(
    const torch::Tensor& squashed) const {
  return unit_box() ? squashed : torch::addcmul(bias_, squashed, scale_);
}

torch::Tensor SquashedGaussianActorImpl::FromBox(
    const torch::Tensor& action) const {
  return unit_box() ? action : (action - bias_) / scale_;
}

}  // namespace vte
