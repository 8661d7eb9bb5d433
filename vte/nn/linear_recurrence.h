// The first-order linear recurrence a_t = x_t + g_t a_{t-1} (a_{-1} = 0)
// along the time axis, forward and backward each one pass, as an autograd
// function. LOVE's abstract state is one (z at reads, the previous state at
// copies); written as a loop of tensor operations it is 2 operations and 2
// autograd nodes per step each way.
//
// Gradients: with G_t the gradient reaching a_t directly, the total
// gradient is g'_t = G_t + g_{t+1} g'_{t+1} (backwards in time), and
// dL/dx_t = g'_t, dL/dg_t = sum_h g'_t,h a_{t-1},h.
//
// Thread safety: none needed (pure function of its inputs).
#ifndef VTE_NN_LINEAR_RECURRENCE_H_
#define VTE_NN_LINEAR_RECURRENCE_H_

#include <torch/torch.h>

namespace vte {

// x [B, T, H], gate [B, T] (float32) -> a [B, T, H]. Differentiable in both.
torch::Tensor LinearRecurrence(const torch::Tensor& x,
                               const torch::Tensor& gate);

}  // namespace vte

#endif  // VTE_NN_LINEAR_RECURRENCE_H_
