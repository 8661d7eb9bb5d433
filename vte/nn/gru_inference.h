// A single-layer, unidirectional GRU forward for inference (no autograd),
// with torch::nn::GRU's equations and weight layout (gates r, z, n):
//   r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//   z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//   h' = (1 - z) * n + z * h
// The input products of every step are one matrix product; each step is then
// one product with W_hh (a matrix-vector product per row for a few rows) and
// the gates in one pass over preallocated buffers, instead of the ~15 tensor
// operations and allocations of ATen's cell. Equal to torch::gru up to float
// rounding (tests/nn/gru_inference_test.cc).
//
// Thread safety: reads its arguments only; concurrent calls are safe.
#ifndef VTE_NN_GRU_INFERENCE_H_
#define VTE_NN_GRU_INFERENCE_H_

#include <torch/torch.h>

namespace vte {

// x [B, T, in] (batch first), zero initial state; w_ih [3H, in], w_hh [3H, H],
// b_ih and b_hh [3H] -> outputs [B, T, H]. float32; call without gradients.
torch::Tensor GruForwardInference(const torch::Tensor& x,
                                  const torch::Tensor& w_ih,
                                  const torch::Tensor& w_hh,
                                  const torch::Tensor& b_ih,
                                  const torch::Tensor& b_hh);

}  // namespace vte

#endif  // VTE_NN_GRU_INFERENCE_H_
