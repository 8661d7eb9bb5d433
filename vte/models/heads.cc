#include "vte/models/heads.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/nn/mlp.h"
#include "vte/nn/module_archive.h"
#include "vte/util/status_macros.h"

namespace vte {

HeadImpl::HeadImpl(int64_t in_dim, const std::vector<int64_t>& hidden,
                   int64_t out_dim)
    : in_dim_(in_dim), out_dim_(out_dim) {
  net_ = register_module("net",
                         MakeMlp(in_dim, hidden, out_dim, Activation::kReLU));
  input_mean_ = register_buffer("input_mean", torch::zeros({in_dim}));
  input_std_ = register_buffer("input_std", torch::ones({in_dim}));
  target_mean_ = register_buffer("target_mean", torch::zeros({out_dim}));
  target_std_ = register_buffer("target_std", torch::ones({out_dim}));
}

torch::Tensor HeadImpl::Standardized(const torch::Tensor& e) {
  return net_->forward((e - input_mean_) / input_std_);
}

torch::Tensor HeadImpl::forward(const torch::Tensor& e) {
  return Standardized(e) * target_std_ + target_mean_;
}

void HeadImpl::SetInputStats(const torch::Tensor& mean,
                             const torch::Tensor& std) {
  torch::NoGradGuard no_grad;
  input_mean_.copy_(mean.reshape({in_dim_}));
  input_std_.copy_(std.reshape({in_dim_}));
}

void HeadImpl::SetTargetStats(const torch::Tensor& mean,
                              const torch::Tensor& std) {
  torch::NoGradGuard no_grad;
  target_mean_.copy_(mean.reshape({out_dim_}));
  target_std_.copy_(std.reshape({out_dim_}));
}

absl::Status SaveHead(Head& head, const std::string& path) {
  return SaveModuleAtomically(*head, "head", path);
}

absl::StatusOr<Head> LoadHead(const std::string& path, int64_t in_dim,
                              const std::vector<int64_t>& hidden,
                              int64_t out_dim) {
  Head head(in_dim, hidden, out_dim);
  VTE_RETURN_IF_ERROR(LoadModuleChecked(*head, "head", path));
  return head;
}

torch::Tensor RelativeError(const torch::Tensor& y_hat,
                            const torch::Tensor& y) {
  return ((y_hat - y).abs() / y.abs().clamp_min(1e-8)).mean();
}

EmbeddingSpread ComputeSpread(const torch::Tensor& e) {
  EmbeddingSpread s;
  if (e.dim() != 2 || e.size(0) == 0) return s;
  auto x = e.to(torch::kFloat64);
  auto mean = x.mean(0), sd = x.std(0, /*unbiased=*/false),
       lo = std::get<0>(x.min(0)), hi = std::get<0>(x.max(0));
  for (int64_t d = 0; d < x.size(1); ++d) {
    s.mean.push_back(mean[d].item<double>());
    s.std.push_back(sd[d].item<double>());
    s.min.push_back(lo[d].item<double>());
    s.max.push_back(hi[d].item<double>());
  }
  s.mean_std = sd.mean().item<double>();
  s.min_std = sd.min().item<double>();
  s.max_std = sd.max().item<double>();
  return s;
}

}  // namespace vte
