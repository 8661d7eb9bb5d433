// Fused single-layer, unidirectional GRUs (torch::nn::GRU's equations and
// weight layout, gates r, z, n, zero initial state):
//   r = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//   z = sigmoid(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r * (W_hn h + b_hn))
//   h' = (1 - z) * n + z * h
// ATen's GRU cell is about 15 tensor operations (and as many autograd
// nodes) per step; LOVE's skill GRU runs 250 steps in two directions on
// every Embed and every training step. Here the input products of all steps
// are one matrix product, and a step is one product with W_hh plus the gates:
//  - GruForwardInference (no autograd): for small batches BLAS on raw
//    pointers (a matrix-vector product per row for a few rows) and one scalar
//    pass over the gates; for larger ones ATen's vectorised kernels on
//    preallocated buffers.
//  - GruForwardTraining (one autograd function): the forward saves each
//    step's gates, the backward runs back through time with one product per
//    step and forms the weight gradients as three products over all steps.
// Both equal torch::gru (outputs and gradients) up to float rounding
// (tests/nn/fused_gru_test.cc). Thread safety: pure functions.
#ifndef VTE_NN_FUSED_GRU_H_
#define VTE_NN_FUSED_GRU_H_

#include <torch/torch.h>

namespace vte {

// x [B, T, in] (batch first); w_ih [3H, in], w_hh [3H, H], b_ih, b_hh [3H]
// -> outputs [B, T, H] (float32). Call without gradients.
torch::Tensor GruForwardInference(const torch::Tensor& x,
                                  const torch::Tensor& w_ih,
                                  const torch::Tensor& w_hh,
                                  const torch::Tensor& b_ih,
                                  const torch::Tensor& b_hh);

// The same, differentiable in all five inputs.
torch::Tensor GruForwardTraining(const torch::Tensor& x,
                                 const torch::Tensor& w_ih,
                                 const torch::Tensor& w_hh,
                                 const torch::Tensor& b_ih,
                                 const torch::Tensor& b_hh);

}  // namespace vte

#endif  // VTE_NN_FUSED_GRU_H_
