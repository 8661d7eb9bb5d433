// Reusable sequence-model pieces: a pre-norm transformer encoder with a
// key-padding mask, and sinusoidal positional encodings. Used by VTE and
// GCPC.
//
// Masking contract: `mask` [B, T] is true on valid steps. Padded keys get no
// attention weight, so the outputs at valid positions do not depend on what
// the padded positions hold (in eval mode they are bit-for-bit those of the
// unpadded sequence up to floating-point summation order). Outputs at padded
// positions are computed but meaningless; callers must ignore them. Every row
// needs at least one valid step.
#ifndef VTE_NN_TRANSFORMER_H_
#define VTE_NN_TRANSFORMER_H_

#include <torch/torch.h>

#include "vte/nn/mlp.h"

namespace vte {

// Multi-head scaled dot-product self-attention with a key-padding mask.
// Submodules: "qkv" (width -> 3 width), "out" (width -> width).
class MaskedSelfAttentionImpl : public torch::nn::Module {
 public:
  MaskedSelfAttentionImpl(int64_t width, int64_t heads, double dropout);

  // x [B, T, width], mask [B, T] bool -> [B, T, width].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);

 private:
  int64_t width_;
  int64_t heads_;
  torch::nn::Linear qkv_{nullptr};
  torch::nn::Linear out_{nullptr};
  torch::nn::Dropout attn_dropout_{nullptr};
};
TORCH_MODULE(MaskedSelfAttention);

// One pre-norm block: x + Dropout(Attn(LN(x))), then x + Dropout(FFN(LN(x)))
// with FFN = Linear(width, ffn) -> activation -> Dropout -> Linear(ffn, width).
// Submodules: "norm1", "attn", "norm2", "ffn_in", "ffn_out".
class TransformerBlockImpl : public torch::nn::Module {
 public:
  TransformerBlockImpl(int64_t width, int64_t heads, int64_t ffn,
                       double dropout, Activation activation);

  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);

 private:
  Activation activation_;
  torch::nn::LayerNorm norm1_{nullptr};
  MaskedSelfAttention attn_{nullptr};
  torch::nn::LayerNorm norm2_{nullptr};
  torch::nn::Linear ffn_in_{nullptr};
  torch::nn::Linear ffn_out_{nullptr};
  torch::nn::Dropout dropout_{nullptr};
};
TORCH_MODULE(TransformerBlock);

// `layers` pre-norm blocks followed by a final LayerNorm (pre-norm stacks
// need it: the residual stream is otherwise never normalised).
// Submodules: "blocks" (a ModuleList "0", "1", ...), "norm".
class TransformerEncoderImpl : public torch::nn::Module {
 public:
  // `activation` must be kReLU or kGELU. width % heads == 0.
  TransformerEncoderImpl(int64_t width, int64_t layers, int64_t heads,
                         int64_t ffn, double dropout, Activation activation);

  // x [B, T, width], mask [B, T] bool (true = valid) -> [B, T, width].
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);

  int64_t width() const { return width_; }

 private:
  int64_t width_;
  torch::nn::ModuleList blocks_{nullptr};
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(TransformerEncoder);

// The sinusoidal table of "Attention Is All You Need": [steps, width] with
// PE[t, 2i] = sin(t / 10000^(2i / width)), PE[t, 2i + 1] = cos(...). Odd
// widths drop the last cosine. Positions start at 0 for every row, so a
// padded batch gives each valid step the same encoding as alone.
torch::Tensor SinusoidalPositionalEncoding(int64_t steps, int64_t width);

}  // namespace vte

#endif  // VTE_NN_TRANSFORMER_H_
