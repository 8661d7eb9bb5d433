#include "vte/nn/mlp.h"

namespace vte {

std::vector<int64_t> Hidden(int layers, int64_t width) {
  return std::vector<int64_t>(layers, width);
}

torch::nn::Sequential MakeMlp(int64_t in_dim,
                              const std::vector<int64_t>& hidden,
                              int64_t out_dim, Activation act) {
  torch::nn::Sequential seq;
  int64_t width = in_dim;
  for (int64_t h : hidden) {
    seq->push_back(torch::nn::Linear(width, h));
    switch (act) {
      case Activation::kReLU:
        seq->push_back(torch::nn::ReLU());
        break;
      case Activation::kELU:
        seq->push_back(torch::nn::ELU());
        break;
      case Activation::kGELU:
        seq->push_back(torch::nn::GELU());
        break;
      case Activation::kTanh:
        seq->push_back(torch::nn::Tanh());
        break;
    }
    width = h;
  }
  seq->push_back(torch::nn::Linear(width, out_dim));
  return seq;
}

torch::Tensor ForwardRowByRow(torch::nn::Sequential& net,
                              const torch::Tensor& x) {
  torch::Tensor h = x;
  for (torch::nn::AnyModule& module : *net) {
    auto* linear = module.ptr()->as<torch::nn::Linear>();
    if (linear == nullptr) {
      h = module.forward(h);
      continue;
    }
    std::vector<torch::Tensor> rows;
    rows.reserve(h.size(0));
    for (int64_t r = 0; r < h.size(0); ++r)
      rows.push_back(at::addmv(linear->bias, linear->weight, h[r]));
    h = rows.size() == 1 ? rows[0].unsqueeze(0) : torch::stack(rows);
  }
  return h;
}

}  // namespace vte
