#include "vte/nn/flat_adam.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_set>

#include "vte/nn/adam_kernel.h"

namespace vte {
namespace {

using torch::optim::AdamOptions;
using torch::optim::AdamParamState;

std::string StateKey(const torch::Tensor& p) {
  return c10::guts::to_string(p.unsafeGetTensorImpl());
}

// A tensor sharing `flat`'s memory at `offset` with `like`'s shape. Made with
// set_ rather than narrow(): a view would be an autograd view, which
// zero_grad's detach_() refuses.
torch::Tensor SliceOf(const torch::Tensor& flat, int64_t offset,
                      const torch::Tensor& like) {
  torch::NoGradGuard no_grad;
  torch::Tensor t = torch::empty({0}, flat.options());
  t.set_(flat.storage(), flat.storage_offset() + offset, like.sizes(),
         like.contiguous().strides());
  return t;
}

float* At(const torch::Tensor& flat, int64_t offset) {
  return flat.data_ptr<float>() + offset;
}

std::vector<torch::Tensor> Checked(const std::vector<torch::Tensor>& params) {
  std::unordered_set<const void*> seen;
  for (const torch::Tensor& p : params) {
    if (!p.defined() || p.scalar_type() != torch::kFloat || !p.is_cpu()) {
      throw std::invalid_argument(
          "FlatAdam: every parameter must be a float32 CPU tensor");
    }
    if (!seen.insert(p.unsafeGetTensorImpl()).second) {
      throw std::invalid_argument("FlatAdam: a parameter is listed twice");
    }
  }
  return params;
}

}  // namespace

FlatAdam::FlatAdam(const std::vector<torch::Tensor>& params,
                   AdamOptions options)
    : torch::optim::Adam(Checked(params), options), params_(params) {
  int64_t total = 0;
  for (const torch::Tensor& p : params_) {
    offsets_.push_back(total);
    total += p.numel();
  }
  param_ = torch::empty({total});
  grad_ = torch::zeros({total});
  exp_avg_ = torch::zeros({total});
  exp_avg_sq_ = torch::zeros({total});
  if (options.amsgrad()) max_exp_avg_sq_ = torch::zeros({total});
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < params_.size(); ++i) {
      torch::Tensor& p = params_[i];
      torch::Tensor slice = SliceOf(param_, offsets_[i], p);
      slice.copy_(p);
      p.set_data(slice);
      p.mutable_grad() = SliceOf(grad_, offsets_[i], p);
    }
  }
  BindState();
}

void FlatAdam::Rebind() {
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i];
    float* home = At(param_, offsets_[i]);
    if (p.data_ptr<float>() != home) {
      torch::Tensor slice = SliceOf(param_, offsets_[i], p);
      slice.copy_(p);
      p.set_data(slice);
    }
    torch::Tensor& g = p.mutable_grad();
    if (!g.defined() || g.data_ptr<float>() != At(grad_, offsets_[i])) {
      torch::Tensor slice = SliceOf(grad_, offsets_[i], p);
      if (g.defined()) {
        slice.copy_(g);
      } else {
        slice.zero_();
      }
      g = slice;
    }
  }
}

void FlatAdam::BindState() {
  const bool amsgrad =
      static_cast<const AdamOptions&>(param_groups_[0].options()).amsgrad();
  states_.assign(params_.size(), nullptr);
  for (size_t i = 0; i < params_.size(); ++i) {
    const torch::Tensor& p = params_[i];
    auto state = std::make_unique<AdamParamState>();
    state->step(steps_);
    state->exp_avg(SliceOf(exp_avg_, offsets_[i], p));
    state->exp_avg_sq(SliceOf(exp_avg_sq_, offsets_[i], p));
    if (amsgrad)
      state->max_exp_avg_sq(SliceOf(max_exp_avg_sq_, offsets_[i], p));
    states_[i] = state.get();
    state_[StateKey(p)] = std::move(state);
  }
}

torch::Tensor FlatAdam::step(LossClosure closure) {
  torch::NoGradGuard no_grad;
  torch::Tensor loss = {};
  if (closure != nullptr) {
    at::AutoGradMode enable_grad(true);
    loss = closure();
  }
  Rebind();
  const auto& o = static_cast<const AdamOptions&>(param_groups_[0].options());
  ++steps_;
  const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
  AdamKernelCoefficients c;
  c.b1 = static_cast<float>(beta1);
  c.b2 = static_cast<float>(beta2);
  c.c1 = static_cast<float>(1 - beta1);
  c.c2 = static_cast<float>(1 - beta2);
  c.sqrt_bc2 = static_cast<float>(
      std::sqrt(1 - std::pow(beta2, static_cast<double>(steps_))));
  c.step_size = static_cast<float>(
      o.lr() / (1 - std::pow(beta1, static_cast<double>(steps_))));
  c.eps = static_cast<float>(o.eps());
  c.wd = static_cast<float>(o.weight_decay());
  float* vmax = o.amsgrad() ? max_exp_avg_sq_.data_ptr<float>() : nullptr;
  FusedAdamPass(param_.numel(), c, param_.data_ptr<float>(),
                grad_.data_ptr<float>(), exp_avg_.data_ptr<float>(),
                exp_avg_sq_.data_ptr<float>(), vmax);
  for (AdamParamState* state : states_) state->step(steps_);
  return loss;
}

void FlatAdam::load(torch::serialize::InputArchive& archive) {
  torch::optim::Adam::load(archive);
  torch::NoGradGuard no_grad;
  const bool amsgrad =
      static_cast<const AdamOptions&>(param_groups_[0].options()).amsgrad();
  if (amsgrad && !max_exp_avg_sq_.defined()) {
    max_exp_avg_sq_ = torch::zeros_like(exp_avg_);
  }
  // the archive's moments into the buffers (zero where it has none)
  exp_avg_.zero_();
  exp_avg_sq_.zero_();
  if (max_exp_avg_sq_.defined()) max_exp_avg_sq_.zero_();
  steps_ = 0;
  for (size_t i = 0; i < params_.size(); ++i) {
    const torch::Tensor& p = params_[i];
    auto it = state_.find(StateKey(p));
    if (it == state_.end()) continue;
    const auto& s = static_cast<const AdamParamState&>(*it->second);
    steps_ = std::max(steps_, s.step());
    if (s.exp_avg().defined())
      SliceOf(exp_avg_, offsets_[i], p).copy_(s.exp_avg().view_as(p));
    if (s.exp_avg_sq().defined())
      SliceOf(exp_avg_sq_, offsets_[i], p).copy_(s.exp_avg_sq().view_as(p));
    if (amsgrad && s.max_exp_avg_sq().defined()) {
      SliceOf(max_exp_avg_sq_, offsets_[i], p)
          .copy_(s.max_exp_avg_sq().view_as(p));
    }
  }
  BindState();
  Rebind();
}

}  // namespace vte
