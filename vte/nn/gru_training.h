// A single-layer, unidirectional GRU (torch::nn::GRU's equations and weight
// layout, gates r, z, n, zero initial state) as one autograd function for
// training: the forward pass saves each step's gates, the backward pass runs
// back through time with one matrix product per step and the weight
// gradients as three products over all steps at the end. ATen's GRU builds
// about 15 autograd nodes per step instead (LOVE's skill GRU: 250 steps,
// two directions, every training step).
//
// Equal to torch::gru's outputs and gradients up to float rounding
// (tests/nn/gru_training_test.cc). Thread safety: a pure function.
#ifndef VTE_NN_GRU_TRAINING_H_
#define VTE_NN_GRU_TRAINING_H_

#include <torch/torch.h>

namespace vte {

// x [B, T, in] (batch first); w_ih [3H, in], w_hh [3H, H], b_ih, b_hh [3H]
// -> outputs [B, T, H], differentiable in all five (float32).
torch::Tensor GruForwardTraining(const torch::Tensor& x,
                                 const torch::Tensor& w_ih,
                                 const torch::Tensor& w_hh,
                                 const torch::Tensor& b_ih,
                                 const torch::Tensor& b_hh);

}  // namespace vte

#endif  // VTE_NN_GRU_TRAINING_H_
