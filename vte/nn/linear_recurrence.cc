#include "vte/nn/linear_recurrence.h"

namespace vte {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::variable_list;

class LinearRecurrenceFunction
    : public torch::autograd::Function<LinearRecurrenceFunction> {
 public:
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& gate) {
    const torch::Tensor xc = x.contiguous(), gc = gate.contiguous();
    const int64_t rows = xc.size(0), steps = xc.size(1), width = xc.size(2);
    auto a = torch::empty_like(xc);
    const float* xp = xc.data_ptr<float>();
    const float* gp = gc.data_ptr<float>();
    float* ap = a.data_ptr<float>();
    for (int64_t b = 0; b < rows; ++b) {
      const float* prev = nullptr;
      for (int64_t t = 0; t < steps; ++t) {
        const int64_t at = (b * steps + t) * width;
        const float g = gp[b * steps + t];
        for (int64_t h = 0; h < width; ++h) {
          ap[at + h] = xp[at + h] + (prev != nullptr ? g * prev[h] : 0.0f);
        }
        prev = ap + at;
      }
    }
    ctx->save_for_backward({gc, a});
    return a;
  }

  static variable_list backward(AutogradContext* ctx, variable_list grads) {
    const variable_list saved = ctx->get_saved_variables();
    const torch::Tensor& gate = saved[0];
    const torch::Tensor& a = saved[1];
    const torch::Tensor g_out = grads[0].contiguous();
    const int64_t rows = a.size(0), steps = a.size(1), width = a.size(2);
    auto gx = torch::empty_like(a);
    auto ggate = torch::zeros_like(gate);
    const float* gop = g_out.data_ptr<float>();
    const float* gp = gate.data_ptr<float>();
    const float* ap = a.data_ptr<float>();
    float* gxp = gx.data_ptr<float>();
    float* ggp = ggate.data_ptr<float>();
    for (int64_t b = 0; b < rows; ++b) {
      for (int64_t t = steps - 1; t >= 0; --t) {
        const int64_t at = (b * steps + t) * width;
        // the total gradient at a_t: direct, plus through a_{t+1}
        const float next_gate = t + 1 < steps ? gp[b * steps + t + 1] : 0.0f;
        float dot = 0.0f;
        for (int64_t h = 0; h < width; ++h) {
          const float total =
              gop[at + h] +
              (t + 1 < steps ? next_gate * gxp[at + width + h] : 0.0f);
          gxp[at + h] = total;
          if (t > 0) dot += total * ap[at - width + h];
        }
        ggp[b * steps + t] = dot;
      }
    }
    return {gx, ggate};
  }
};

}  // namespace

torch::Tensor LinearRecurrence(const torch::Tensor& x,
                               const torch::Tensor& gate) {
  return LinearRecurrenceFunction::apply(x, gate);
}

}  // namespace vte
