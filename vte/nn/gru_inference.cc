#include "vte/nn/gru_inference.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "vte/nn/mlp.h"

namespace vte {
namespace {

// The Fortran BLAS libtorch itself calls (Debian: libblas.so.3, OpenBLAS by
// the alternatives system), looked up at run time as compute_threads.cc
// does, so that a small-batch step builds no tensor at all.
using Sgemv = void (*)(const char*, const int*, const int*, const float*,
                       const float*, const int*, const float*, const int*,
                       const float*, float*, const int*);
using Sgemm = void (*)(const char*, const char*, const int*, const int*,
                       const int*, const float*, const float*, const int*,
                       const float*, const int*, const float*, float*,
                       const int*);
struct Blas {
  Sgemv sgemv = reinterpret_cast<Sgemv>(dlsym(RTLD_DEFAULT, "sgemv_"));
  Sgemm sgemm = reinterpret_cast<Sgemm>(dlsym(RTLD_DEFAULT, "sgemm_"));
  bool found() const { return sgemv != nullptr && sgemm != nullptr; }
};
const Blas& FortranBlas() {
  static const Blas blas;
  return blas;
}

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// Below this many state values per step the gates are one scalar pass (no
// per-operation overhead); above it ATen's vectorised kernels win.
constexpr int64_t kScalarGateValues = 2048;

// The gates of one step, in place: gi [B, 3H] (input products with b_ih),
// hh [B, 3H] (state products with b_hh), h [B, H] the previous state,
// out [B, H] the new one.
void GatesScalar(const float* gi, const float* hh, const float* h, float* out,
                 int64_t rows, int64_t hidden) {
  for (int64_t b = 0; b < rows; ++b) {
    const float* gir = gi + b * 3 * hidden;
    const float* hhr = hh + b * 3 * hidden;
    for (int64_t j = 0; j < hidden; ++j) {
      const float r = Sigmoid(gir[j] + hhr[j]);
      const float z = Sigmoid(gir[hidden + j] + hhr[hidden + j]);
      const float n = std::tanh(gir[2 * hidden + j] + r * hhr[2 * hidden + j]);
      out[b * hidden + j] = n + z * (h[b * hidden + j] - n);
    }
  }
}

// hh [B, 3H] = b_hh + h [B, H] W_hh^T (W_hh row-major [3H, H]), through
// BLAS directly: matrix-vector per row for a few rows, else one product.
void StateProducts(const Blas& blas, const float* w_hh, const float* b_hh,
                   const float* h, float* hh, int64_t rows, int64_t hidden) {
  const int n3 = static_cast<int>(3 * hidden), nh = static_cast<int>(hidden);
  const float one = 1.0f;
  const int inc = 1;
  for (int64_t b = 0; b < rows; ++b) std::copy(b_hh, b_hh + n3, hh + b * n3);
  if (rows <= kRowByRowMaxRows) {
    // column-major, W_hh is the H x 3H matrix A and hh_b = A^T h_b
    for (int64_t b = 0; b < rows; ++b) {
      blas.sgemv("T", &nh, &n3, &one, w_hh, &nh, h + b * nh, &inc, &one,
                 hh + b * n3, &inc);
    }
    return;
  }
  // column-major: hh^T (3H x B) = A^T (3H x H) h^T (H x B)
  const int nb = static_cast<int>(rows);
  blas.sgemm("T", "N", &n3, &nb, &nh, &one, w_hh, &nh, h, &nh, &one, hh, &n3);
}

}  // namespace

torch::Tensor GruForwardInference(const torch::Tensor& x,
                                  const torch::Tensor& w_ih,
                                  const torch::Tensor& w_hh,
                                  const torch::Tensor& b_ih,
                                  const torch::Tensor& b_hh) {
  torch::NoGradGuard no_grad;
  const int64_t batch = x.size(0), steps = x.size(1), in = x.size(2);
  const int64_t hidden = w_hh.size(1);
  // every step's input products at once, time-major: [T, B, 3H]
  const torch::Tensor gi =
      torch::addmm(b_ih, x.transpose(0, 1).reshape({steps * batch, in}),
                   w_ih.t())
          .view({steps, batch, 3 * hidden});
  auto out = torch::empty({steps, batch, hidden}, x.options());
  auto hh = torch::empty({batch, 3 * hidden}, x.options());
  const Blas& blas = FortranBlas();
  if (batch * hidden <= kScalarGateValues && blas.found()) {
    // small batches: BLAS and one scalar pass per step on raw pointers
    const torch::Tensor w = w_hh.contiguous(), bias = b_hh.contiguous();
    const std::vector<float> zero(batch * hidden, 0.0f);
    const float* gip = gi.data_ptr<float>();
    float* op = out.data_ptr<float>();
    float* hhp = hh.data_ptr<float>();
    for (int64_t t = 0; t < steps; ++t) {
      const float* h = t == 0 ? zero.data() : op + (t - 1) * batch * hidden;
      StateProducts(blas, w.data_ptr<float>(), bias.data_ptr<float>(), h, hhp,
                    batch, hidden);
      GatesScalar(gip + t * batch * 3 * hidden, hhp, h, op + t * batch * hidden,
                  batch, hidden);
    }
    return out.transpose(0, 1);
  }
  // larger batches (or no BLAS symbols): the gates in ATen's vectorised kernels
  // on preallocated buffers
  auto zero = torch::zeros({batch, hidden}, x.options());
  const torch::Tensor w_hh_t = w_hh.t();
  auto rz = torch::empty({batch, 2 * hidden}, x.options());
  auto n = torch::empty({batch, hidden}, x.options());
  for (int64_t t = 0; t < steps; ++t) {
    const torch::Tensor h = t == 0 ? zero : out[t - 1];
    at::addmm_out(hh, b_hh, h, w_hh_t);
    const torch::Tensor git = gi[t];
    torch::Tensor next = out[t];
    at::add_out(rz, git.narrow(1, 0, 2 * hidden), hh.narrow(1, 0, 2 * hidden));
    rz.sigmoid_();
    at::mul_out(n, rz.narrow(1, 0, hidden), hh.narrow(1, 2 * hidden, hidden));
    n.add_(git.narrow(1, 2 * hidden, hidden)).tanh_();
    at::sub_out(next, h, n);
    next.mul_(rz.narrow(1, hidden, hidden)).add_(n);
  }
  return out.transpose(0, 1);
}

}  // namespace vte
