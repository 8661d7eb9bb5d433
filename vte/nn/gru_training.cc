#include "vte/nn/gru_training.h"

namespace vte {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class GruFunction : public torch::autograd::Function<GruFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& w_ih,
                               const torch::Tensor& w_hh,
                               const torch::Tensor& b_ih,
                               const torch::Tensor& b_hh) {
    const int64_t batch = x.size(0), steps = x.size(1), in = x.size(2);
    const int64_t h = w_hh.size(1);
    // time-major input and every step's input products at once
    const torch::Tensor xt = x.transpose(0, 1).reshape({steps * batch, in});
    const torch::Tensor gi =
        torch::addmm(b_ih, xt, w_ih.t()).view({steps, batch, 3 * h});
    auto out = torch::empty({steps, batch, h}, x.options());
    // saved per step: r, z, n and the state product of the n gate
    auto r = torch::empty({steps, batch, h}, x.options());
    auto z = torch::empty_like(r), n = torch::empty_like(r);
    auto hh_n = torch::empty_like(r);
    auto hh = torch::empty({batch, 3 * h}, x.options());
    auto zero = torch::zeros({batch, h}, x.options());
    const torch::Tensor w_hh_t = w_hh.t();
    for (int64_t t = 0; t < steps; ++t) {
      const torch::Tensor prev = t == 0 ? zero : out[t - 1];
      at::addmm_out(hh, b_hh, prev, w_hh_t);
      const torch::Tensor git = gi[t];
      torch::Tensor rt = r[t], zt = z[t], nt = n[t], ht = out[t];
      at::add_out(rt, git.narrow(1, 0, h), hh.narrow(1, 0, h));
      rt.sigmoid_();
      at::add_out(zt, git.narrow(1, h, h), hh.narrow(1, h, h));
      zt.sigmoid_();
      hh_n[t].copy_(hh.narrow(1, 2 * h, h));
      at::mul_out(nt, rt, hh.narrow(1, 2 * h, h));
      nt.add_(git.narrow(1, 2 * h, h)).tanh_();
      at::sub_out(ht, prev, nt);
      ht.mul_(zt).add_(nt);
    }
    ctx->save_for_backward({xt, w_ih, w_hh, out, r, z, n, hh_n});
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

torch::Tensor GruForwardTraining(const torch::Tensor& x,
                                 const torch::Tensor& w_ih,
                                 const torch::Tensor& w_hh,
                                 const torch::Tensor& b_ih,
                                 const torch::Tensor& b_hh) {
  return GruFunction::apply(x, w_ih, w_hh, b_ih, b_hh);
}

}  // namespace vte
