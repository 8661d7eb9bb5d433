#include "vte/dist/all_reduce_with_grad.h"

#include <torch/torch.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace vte {
namespace {

// Sums a copy of `x` over the ranks; throws with the group's message.
at::Tensor SumCopy(ProcessGroup& group, const at::Tensor& x, const char* what) {
  std::vector<at::Tensor> one = {x.detach().contiguous().clone()};
  if (absl::Status s = group.AllReduceSum(one); !s.ok()) {
    throw std::runtime_error(std::string(what) + ": " +
                             std::string(s.message()));
  }
  return one[0];
}

class AllReduceSumFunction
    : public torch::autograd::Function<AllReduceSumFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx,
                            const at::Tensor& x, int64_t group_address) {
    ctx->saved_data["group"] = group_address;
    return SumCopy(*Group(group_address), x, "a forward all-reduce");
  }
  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grad) {
    ProcessGroup* group = Group(ctx->saved_data["group"].toInt());
    return {SumCopy(*group, grad[0], "a backward all-reduce"), at::Tensor()};
  }

 private:
  static ProcessGroup* Group(int64_t address) {
    return reinterpret_cast<ProcessGroup*>(address);
  }
};

}  // namespace

at::Tensor AllReduceSumWithGrad(ProcessGroup* group, const at::Tensor& x) {
  if (group == nullptr || group->world_size() == 1) return x;
  return AllReduceSumFunction::apply(x, reinterpret_cast<int64_t>(group));
}

std::function<at::Tensor(const at::Tensor&)> SumOverRanksWithGrad(
    ProcessGroup* group) {
  return
      [group](const at::Tensor& x) { return AllReduceSumWithGrad(group, x); };
}

}  // namespace vte
