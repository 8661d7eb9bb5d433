#include "vte/nn/adam_kernel.h"

#include <algorithm>
#include <cmath>

namespace vte {

// Branch-free loops the compiler vectorises (-O3 -fno-math-errno for this
// file), built for AVX-512, AVX2 and the baseline and picked at load time.
__attribute__((target_clones("avx512f", "avx2", "default"))) void FusedAdamPass(
    int64_t n, const AdamKernelCoefficients& c, float* __restrict p,
    const float* __restrict g, float* __restrict m, float* __restrict v,
    float* __restrict vmax) {
  const AdamKernelCoefficients k = c;
  if (vmax == nullptr) {
    for (int64_t i = 0; i < n; ++i) {
      const float gi = g[i] + k.wd * p[i];
      const float mi = m[i] * k.b1 + k.c1 * gi;
      const float vi = v[i] * k.b2 + k.c2 * gi * gi;
      m[i] = mi;
      v[i] = vi;
      p[i] -= k.step_size * (mi / (std::sqrt(vi) / k.sqrt_bc2 + k.eps));
    }
    return;
  }
  for (int64_t i = 0; i < n; ++i) {
    const float gi = g[i] + k.wd * p[i];
    const float mi = m[i] * k.b1 + k.c1 * gi;
    const float vi = v[i] * k.b2 + k.c2 * gi * gi;
    const float top = std::max(vmax[i], vi);
    m[i] = mi;
    v[i] = vi;
    vmax[i] = top;
    p[i] -= k.step_size * (mi / (std::sqrt(top) / k.sqrt_bc2 + k.eps));
  }
}

}  // namespace vte
