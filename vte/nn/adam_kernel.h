// The arithmetic of one Adam step over flat float arrays, for FlatAdam. Kept
// apart from torch so it can be compiled for vectorisation (its own flags in
// vte/nn/CMakeLists.txt) without the shared precompiled header.
#ifndef VTE_NN_ADAM_KERNEL_H_
#define VTE_NN_ADAM_KERNEL_H_

#include <cstdint>

namespace vte {

struct AdamKernelCoefficients {
  float b1 = 0.9f, b2 = 0.999f;  // betas
  float c1 = 0.1f, c2 = 0.001f;  // 1 - betas
  float sqrt_bc2 = 1.0f;         // sqrt(1 - beta2^t)
  float step_size = 1e-3f;       // lr / (1 - beta1^t)
  float eps = 1e-8f;
  float wd = 0.0f;  // L2 weight decay added to the gradient
};

// For i < n, in place, by torch::optim::Adam's formula:
//   g' = g + wd p;  m = b1 m + c1 g';  v = b2 v + c2 g'^2;
//   vmax = max(vmax, v) (AMSGrad, when vmax is not null);
//   p -= step_size m / (sqrt(v or vmax) / sqrt_bc2 + eps).
// The arrays must not overlap. The gradient is read, never written.
void FusedAdamPass(int64_t n, const AdamKernelCoefficients& c, float* p,
                   const float* g, float* m, float* v, float* vmax);

}  // namespace vte

#endif  // VTE_NN_ADAM_KERNEL_H_
