#include "vte/nn/squashed_gaussian_actor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "vte/nn/mlp.h"

namespace vte {
namespace {
const double kLogSqrt2Pi = 0.5 * std::log(2.0 * M_PI);

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

// softplus as torch computes it (linear above 20)
inline float Softplus(float x) {
  return x > 20.0f ? x : std::log1p(std::exp(x));
}

// The reparameterised sample and its log density in one pass, forward and
// backward, instead of some twenty small tensor operations each way (a
// visible share of a SAC update at small batches). From the network output
// [..., 2A] = [mean, raw log std] and the noise eps [..., A]:
//   log_std = clamp(raw, -5, 2), u = mean + exp(log_std) eps, a = tanh(u),
//   log_prob = sum_j -eps^2 / 2 - log_std - log sqrt(2 pi)
//                    - 2 (log 2 - u - softplus(-2u))          [..., 1]
// Gradients (eps is a constant): d a / d u = 1 - a^2, d log_prob / d u = 2a,
// d u / d log_std = exp(log_std) eps, d log_prob / d log_std = -1 directly,
// and the clamp passes the gradient only inside [-5, 2].
class SquashedSample : public torch::autograd::Function<SquashedSample> {
 public:
  static variable_list forward(AutogradContext* ctx, const torch::Tensor& out,
                               const torch::Tensor& eps) {
    const int64_t acts = eps.size(-1);
    const int64_t rows = eps.numel() / std::max<int64_t>(1, acts);
    const torch::Tensor o = out.reshape({rows, 2 * acts}).contiguous();
    const torch::Tensor e = eps.reshape({rows, acts}).contiguous();
    auto action = torch::empty({rows, acts}, out.options());
    auto log_prob = torch::empty({rows, 1}, out.options());
    // for the backward: std * eps, and 1 where the clamp passes gradients
    auto slope = torch::empty({rows, acts}, out.options());
    auto inside = torch::empty({rows, acts}, out.options());
    const float* op = o.data_ptr<float>();
    const float* ep = e.data_ptr<float>();
    float* ap = action.data_ptr<float>();
    float* lp = log_prob.data_ptr<float>();
    float* sp = slope.data_ptr<float>();
    float* ip = inside.data_ptr<float>();
    const float lo = SquashedGaussianActorImpl::kLogStdMin,
                hi = SquashedGaussianActorImpl::kLogStdMax;
    const float log2 = static_cast<float>(std::log(2.0)),
                c = static_cast<float>(kLogSqrt2Pi);
    for (int64_t r = 0; r < rows; ++r) {
      float sum = 0.0f;
      for (int64_t j = 0; j < acts; ++j) {
        const float raw = op[r * 2 * acts + acts + j];
        const float log_std = std::min(std::max(raw, lo), hi);
        const float noise = ep[r * acts + j];
        const float std_eps = std::exp(log_std) * noise;
        const float u = op[r * 2 * acts + j] + std_eps;
        ap[r * acts + j] = std::tanh(u);
        sp[r * acts + j] = std_eps;
        ip[r * acts + j] = (raw >= lo && raw <= hi) ? 1.0f : 0.0f;
        sum += -0.5f * noise * noise - log_std - c -
               2.0f * (log2 - u - Softplus(-2.0f * u));
      }
      lp[r] = sum;
    }
    ctx->save_for_backward({action, slope, inside});
    std::vector<int64_t> shape(eps.sizes().begin(), eps.sizes().end());
    auto action_out = action.view(shape);
    shape.back() = 1;
    return {action_out, log_prob.view(shape)};
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor& a = saved[0];
    const torch::Tensor& slope = saved[1];
    const torch::Tensor& inside = saved[2];
    const int64_t rows = a.size(0), acts = a.size(1);
    torch::Tensor ga = grads[0].defined()
                           ? grads[0].reshape({rows, acts}).contiguous()
                           : torch::zeros({rows, acts});
    torch::Tensor gl = grads[1].defined()
                           ? grads[1].reshape({rows, 1}).contiguous()
                           : torch::zeros({rows, 1});
    auto grad_out = torch::empty({rows, 2 * acts}, a.options());
    const float* app = a.data_ptr<float>();
    const float* sp = slope.data_ptr<float>();
    const float* ip = inside.data_ptr<float>();
    const float* gap = ga.data_ptr<float>();
    const float* glp = gl.data_ptr<float>();
    float* gp = grad_out.data_ptr<float>();
    for (int64_t r = 0; r < rows; ++r) {
      for (int64_t j = 0; j < acts; ++j) {
        const float aj = app[r * acts + j];
        const float gu = gap[r * acts + j] * (1.0f - aj * aj) + glp[r] * 2 * aj;
        gp[r * 2 * acts + j] = gu;
        gp[r * 2 * acts + acts + j] =
            ip[r * acts + j] * (gu * sp[r * acts + j] - glp[r]);
      }
    }
    std::vector<int64_t> shape(grads[0].defined() ? grads[0].sizes().vec()
                                                  : grads[1].sizes().vec());
    shape.back() = 2 * acts;
    return {grad_out.view(shape), torch::Tensor()};
  }
};

}  // namespace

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
  std::vector<int64_t> noise_shape(x.sizes().begin(), x.sizes().end());
  noise_shape.back() = act_dim_;
  return ForwardWithNoise(x, at::randn(noise_shape, gen, x.options()));
}

ActorOutput SquashedGaussianActorImpl::ForwardWithNoise(
    const torch::Tensor& x, const torch::Tensor& eps) {
  auto out = net_->forward(x);
  std::vector<torch::Tensor> sample = SquashedSample::apply(out, eps);
  auto action = sample[0];
  auto log_prob = sample[1];
  if (!unit_box()) log_prob = log_prob - log_scale_sum_;
  auto mean = out.narrow(-1, 0, act_dim_);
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
