// Adam whose parameters, gradients and moments live in contiguous float
// buffers, so that one step is a single fused pass over memory instead of
// about ten tensor operations (and a temporary) per parameter. The SAC,
// IQ-Learn and representation updates hold 6 to 60 small parameters, where
// the per-operation cost of torch::optim::Adam is a visible share of an
// update on a CPU (bench/sac_bench).
//
// A drop-in torch::optim::Adam: the same options (lr, betas, eps,
// weight_decay, amsgrad), the same update up to float rounding, and the same
// archive: save() / load() are Adam's, so a checkpoint written by either
// loads into the other.
//
// Contract:
//  - At construction every parameter's data becomes a slice of one flat
//    buffer and its .grad a (zeroed) slice of one flat gradient, so the
//    autograd engine accumulates into the flat gradient in place and
//    zero_grad() keeps it. Whoever later rebinds a parameter's data
//    (Module::load does) or its .grad is caught at the next step(): the
//    values are copied back into the buffers and the slices re-bound.
//  - One parameter group of float32 CPU tensors, each a distinct tensor;
//    std::invalid_argument otherwise.
//  - A parameter without a gradient at a step is stepped with a zero one
//    (torch::optim::Adam skips it); a parameter that never had one stays
//    where it is under both.
//  - Not thread-safe, as torch's optimisers.
#ifndef VTE_NN_FLAT_ADAM_H_
#define VTE_NN_FLAT_ADAM_H_

#include <torch/torch.h>

#include <vector>

namespace vte {

class FlatAdam : public torch::optim::Adam {
 public:
  FlatAdam(const std::vector<torch::Tensor>& params,
           torch::optim::AdamOptions options);

  torch::Tensor step(LossClosure closure = nullptr) override;
  void load(torch::serialize::InputArchive& archive) override;

  // The flat gradient (every parameter's .grad is a slice of it), e.g. for
  // one all-reduce or one norm over all of them.
  const torch::Tensor& flat_grad() const { return grad_; }
  int64_t numel() const { return param_.numel(); }

 private:
  // Copies a rebound parameter or gradient back into the buffers and
  // re-binds the slices.
  void Rebind();
  // Points every parameter's Adam state at its slice of the moment buffers.
  void BindState();

  std::vector<torch::Tensor> params_;
  std::vector<int64_t> offsets_;
  // each parameter's entry of state_ (owned there), for the step counts
  std::vector<torch::optim::AdamParamState*> states_;
  torch::Tensor param_, grad_, exp_avg_, exp_avg_sq_, max_exp_avg_sq_;
  int64_t steps_ = 0;
};

}  // namespace vte

#endif  // VTE_NN_FLAT_ADAM_H_
