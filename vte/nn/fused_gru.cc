#include "vte/nn/fused_gru.h"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "vte/nn/mlp.h"

namespace vte {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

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

// Every step's input products at once, time-major: [T, B, 3H].
torch::Tensor InputProducts(const torch::Tensor& xt, const torch::Tensor& w_ih,
                            const torch::Tensor& b_ih, int64_t steps,
                            int64_t batch) {
  return torch::addmm(b_ih, xt, w_ih.t()).view({steps, batch, w_ih.size(0)});
}

// The gates of every step in ATen's kernels, into out [T, B, H]; r, z, n
// and the n gate's state product go to `gates` ([T, B, H] each, kept for a
// backward pass) or, if it is null, to one step's scratch.
struct Gates {
  torch::Tensor r, z, n, hh_n;
};
void AtenSteps(const torch::Tensor& gi, const torch::Tensor& w_hh,
               const torch::Tensor& b_hh, torch::Tensor& out, Gates* gates) {
  const int64_t steps = out.size(0), batch = out.size(1), h = out.size(2);
  const auto options = out.options();
  Gates scratch;
  Gates& g = gates != nullptr ? *gates : scratch;
  const int64_t kept = gates != nullptr ? steps : 1;
  g.r = torch::empty({kept, batch, h}, options);
  g.z = torch::empty_like(g.r);
  g.n = torch::empty_like(g.r);
  g.hh_n = torch::empty_like(g.r);
  auto hh = torch::empty({batch, 3 * h}, options);
  auto zero = torch::zeros({batch, h}, options);
  const torch::Tensor w_hh_t = w_hh.t();
  for (int64_t t = 0; t < steps; ++t) {
    const int64_t s = gates != nullptr ? t : 0;
    const torch::Tensor prev = t == 0 ? zero : out[t - 1];
    at::addmm_out(hh, b_hh, prev, w_hh_t);
    const torch::Tensor git = gi[t];
    torch::Tensor rt = g.r[s], zt = g.z[s], nt = g.n[s], ht = out[t];
    at::add_out(rt, git.narrow(1, 0, h), hh.narrow(1, 0, h));
    rt.sigmoid_();
    at::add_out(zt, git.narrow(1, h, h), hh.narrow(1, h, h));
    zt.sigmoid_();
    g.hh_n[s].copy_(hh.narrow(1, 2 * h, h));
    at::mul_out(nt, rt, hh.narrow(1, 2 * h, h));
    nt.add_(git.narrow(1, 2 * h, h)).tanh_();
    at::sub_out(ht, prev, nt);
    ht.mul_(zt).add_(nt);
  }
}

class GruFunction : public torch::autograd::Function<GruFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& w_ih,
                               const torch::Tensor& w_hh,
                               const torch::Tensor& b_ih,
                               const torch::Tensor& b_hh) {
    const int64_t batch = x.size(0), steps = x.size(1), in = x.size(2);
    const int64_t h = w_hh.size(1);
    // time-major input
    const torch::Tensor xt = x.transpose(0, 1).reshape({steps * batch, in});
    const torch::Tensor gi = InputProducts(xt, w_ih, b_ih, steps, batch);
    auto out = torch::empty({steps, batch, h}, x.options());
    Gates g;
    AtenSteps(gi, w_hh, b_hh, out, &g);
    ctx->save_for_backward({xt, w_ih, w_hh, out, g.r, g.z, g.n, g.hh_n});
    return out.transpose(0, 1);
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list s = ctx->get_saved_variables();
    const torch::Tensor &xt = s[0], &w_ih = s[1], &w_hh = s[2], &out = s[3];
    const torch::Tensor &r = s[4], &z = s[5], &n = s[6], &hh_n = s[7];
    const int64_t steps = out.size(0), batch = out.size(1), h = out.size(2);
    // time-major output gradient
    const torch::Tensor g_out = grads[0].transpose(0, 1).contiguous();
    auto dgi = torch::empty({steps, batch, 3 * h}, out.options());
    auto dhh = torch::empty({steps, batch, 3 * h}, out.options());
    auto carry = torch::zeros({batch, h}, out.options());
    const float* gop = g_out.data_ptr<float>();
    const float* op = out.data_ptr<float>();
    const float* rp = r.data_ptr<float>();
    const float* zp = z.data_ptr<float>();
    const float* np = n.data_ptr<float>();
    const float* hnp = hh_n.data_ptr<float>();
    float* dgip = dgi.data_ptr<float>();
    float* dhhp = dhh.data_ptr<float>();
    for (int64_t t = steps - 1; t >= 0; --t) {
      float* cp = carry.data_ptr<float>();
      // the gates' gradients at step t, one pass (no transcendentals)
      for (int64_t b = 0; b < batch; ++b) {
        for (int64_t j = 0; j < h; ++j) {
          const int64_t i = (t * batch + b) * h + j;
          const float g = gop[i] + cp[b * h + j];
          const float prev = t > 0 ? op[i - batch * h] : 0.0f;
          const float rv = rp[i], zv = zp[i], nv = np[i];
          const float dn = g * (1.0f - zv) * (1.0f - nv * nv);
          const float dz = g * (prev - nv) * zv * (1.0f - zv);
          const float dr = dn * hnp[i] * rv * (1.0f - rv);
          const int64_t k = (t * batch + b) * 3 * h + j;
          dgip[k] = dr;
          dgip[k + h] = dz;
          dgip[k + 2 * h] = dn;
          dhhp[k] = dr;
          dhhp[k + h] = dz;
          dhhp[k + 2 * h] = dn * rv;
          cp[b * h + j] = g * zv;  // through h' = ... + z * h
        }
      }
      // ... and through the state product: carry += dhh_t W_hh
      carry.addmm_(dhh[t], w_hh);
    }
    const torch::Tensor dgi2 = dgi.view({steps * batch, 3 * h});
    const torch::Tensor dhh2 = dhh.view({steps * batch, 3 * h});
    // the previous states of every step, time-major: [0, out_0, ...]
    const torch::Tensor prev =
        torch::cat({torch::zeros({1, batch, h}, out.options()),
                    out.narrow(0, 0, steps - 1)})
            .view({steps * batch, h});
    torch::Tensor dx =
        torch::mm(dgi2, w_ih).view({steps, batch, xt.size(1)}).transpose(0, 1);
    return {dx, torch::mm(dgi2.t(), xt), torch::mm(dhh2.t(), prev), dgi2.sum(0),
            dhh2.sum(0)};
  }
};

}  // namespace

torch::Tensor GruForwardInference(const torch::Tensor& x,
                                  const torch::Tensor& w_ih,
                                  const torch::Tensor& w_hh,
                                  const torch::Tensor& b_ih,
                                  const torch::Tensor& b_hh) {
  torch::NoGradGuard no_grad;
  const int64_t batch = x.size(0), steps = x.size(1), in = x.size(2);
  const int64_t hidden = w_hh.size(1);
  const torch::Tensor gi = InputProducts(
      x.transpose(0, 1).reshape({steps * batch, in}), w_ih, b_ih, steps, batch);
  auto out = torch::empty({steps, batch, hidden}, x.options());
  const Blas& blas = FortranBlas();
  if (batch * hidden <= kScalarGateValues && blas.found()) {
    // small batches: BLAS and one scalar pass per step on raw pointers
    auto hh = torch::empty({batch, 3 * hidden}, x.options());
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
  // larger batches (or no BLAS symbols): ATen's vectorised kernels
  AtenSteps(gi, w_hh, b_hh, out, nullptr);
  return out.transpose(0, 1);
}

torch::Tensor GruForwardTraining(const torch::Tensor& x,
                                 const torch::Tensor& w_ih,
                                 const torch::Tensor& w_hh,
                                 const torch::Tensor& b_ih,
                                 const torch::Tensor& b_hh) {
  return GruFunction::apply(x, w_ih, w_hh, b_ih, b_hh);
}

}  // namespace vte
