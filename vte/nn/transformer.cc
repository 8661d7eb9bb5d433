#include "vte/nn/transformer.h"

#include <cmath>
#include <limits>

namespace vte {

MaskedSelfAttentionImpl::MaskedSelfAttentionImpl(int64_t width, int64_t heads,
                                                 double dropout)
    : width_(width), heads_(heads) {
  TORCH_CHECK(heads > 0 && width % heads == 0, "width ", width,
              " is not a multiple of heads ", heads);
  qkv_ = register_module("qkv", torch::nn::Linear(width, 3 * width));
  out_ = register_module("out", torch::nn::Linear(width, width));
  attn_dropout_ = register_module("attn_dropout", torch::nn::Dropout(dropout));
}

torch::Tensor MaskedSelfAttentionImpl::forward(const torch::Tensor& x,
                                               const torch::Tensor& mask) {
  const int64_t b = x.size(0), t = x.size(1), d = width_ / heads_;
  // [B, T, 3, H, D] -> three [B, H, T, D]
  auto qkv =
      qkv_->forward(x).view({b, t, 3, heads_, d}).permute({2, 0, 3, 1, 4});
  auto q = qkv[0], k = qkv[1], v = qkv[2];
  // padded values are zeroed too, so that 0-weight x non-finite junk cannot
  // leak
  auto key_valid = mask.view({b, 1, t, 1});
  v = v.masked_fill(key_valid.logical_not(), 0.0);
  // the scale on q ([B, H, T, D]), not on the T x T scores
  auto scores = torch::matmul(q * (1.0 / std::sqrt(static_cast<double>(d))),
                              k.transpose(-2, -1));
  scores = scores.masked_fill(mask.view({b, 1, 1, t}).logical_not(),
                              -std::numeric_limits<float>::infinity());
  auto weights = attn_dropout_->forward(torch::softmax(scores, -1));
  auto y =
      torch::matmul(weights, v).permute({0, 2, 1, 3}).reshape({b, t, width_});
  return out_->forward(y);
}

TransformerBlockImpl::TransformerBlockImpl(int64_t width, int64_t heads,
                                           int64_t ffn, double dropout,
                                           Activation activation)
    : activation_(activation) {
  TORCH_CHECK(
      activation == Activation::kReLU || activation == Activation::kGELU,
      "transformer activation must be ReLU or GELU");
  norm1_ = register_module(
      "norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({width})));
  attn_ = register_module("attn", MaskedSelfAttention(width, heads, dropout));
  norm2_ = register_module(
      "norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({width})));
  ffn_in_ = register_module("ffn_in", torch::nn::Linear(width, ffn));
  ffn_out_ = register_module("ffn_out", torch::nn::Linear(ffn, width));
  dropout_ = register_module("dropout", torch::nn::Dropout(dropout));
}

torch::Tensor TransformerBlockImpl::forward(const torch::Tensor& x,
                                            const torch::Tensor& mask) {
  auto h = x + dropout_->forward(attn_->forward(norm1_->forward(x), mask));
  auto f = ffn_in_->forward(norm2_->forward(h));
  f = activation_ == Activation::kGELU ? torch::gelu(f) : torch::relu(f);
  f = ffn_out_->forward(dropout_->forward(f));
  return h + dropout_->forward(f);
}

TransformerEncoderImpl::TransformerEncoderImpl(int64_t width, int64_t layers,
                                               int64_t heads, int64_t ffn,
                                               double dropout,
                                               Activation activation)
    : width_(width) {
  blocks_ = register_module("blocks", torch::nn::ModuleList());
  for (int64_t i = 0; i < layers; ++i) {
    blocks_->push_back(
        TransformerBlock(width, heads, ffn, dropout, activation));
  }
  norm_ = register_module(
      "norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({width})));
}

torch::Tensor TransformerEncoderImpl::forward(const torch::Tensor& x,
                                              const torch::Tensor& mask) {
  TORCH_CHECK(x.dim() == 3 && x.size(2) == width_, "expected x [B, T, ", width_,
              "], got ", x.sizes());
  TORCH_CHECK(
      mask.dim() == 2 && mask.size(0) == x.size(0) && mask.size(1) == x.size(1),
      "mask must be [B, T], got ", mask.sizes());
  const auto valid = mask.to(torch::kBool);
  auto h = x;
  for (const auto& block : *blocks_)
    h = block->as<TransformerBlockImpl>()->forward(h, valid);
  return norm_->forward(h);
}

torch::Tensor SinusoidalPositionalEncoding(int64_t steps, int64_t width) {
  auto pe = torch::zeros({steps, width});
  auto position = torch::arange(steps, torch::kFloat32).unsqueeze(1);  // [T, 1]
  auto even = torch::arange(0, width, 2, torch::kFloat32);             // 2i
  auto freq =
      torch::exp(even * (-std::log(10000.0) / static_cast<double>(width)));
  auto angle = position * freq.unsqueeze(0);  // [T, ceil(W / 2)]
  using torch::indexing::None;
  using torch::indexing::Slice;
  pe.index_put_({Slice(), Slice(0, None, 2)}, torch::sin(angle));
  const int64_t odd = width / 2;
  pe.index_put_({Slice(), Slice(1, None, 2)},
                torch::cos(angle.index({Slice(), Slice(0, odd)})));
  return pe;
}

}  // namespace vte
