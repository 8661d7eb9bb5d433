#include "vte/bundle/bundle_policy.h"

#include <torch/torch.h>

#include <vector>

namespace vte {

ConditionalPolicy BundleActPolicy(const Bundle& bundle,
                                  absl::Status* first_error) {
  const Bundle* b = &bundle;
  const int64_t act_dim = bundle.manifest().act_dim();
  return [b, act_dim, first_error](const torch::Tensor& obs,
                                   const torch::Tensor& cond) {
    const torch::Tensor o = obs.contiguous(), c = cond.contiguous();
    std::vector<float> actions;
    const absl::Status s =
        b->Act(absl::MakeConstSpan(o.data_ptr<float>(), o.numel()),
               absl::MakeConstSpan(c.data_ptr<float>(), c.numel()),
               /*deterministic=*/true, /*seed=*/0, &actions);
    if (!s.ok()) {
      if (first_error->ok()) *first_error = s;
      return torch::zeros({o.size(0), act_dim});
    }
    return torch::tensor(actions).reshape({o.size(0), act_dim});
  };
}

}  // namespace vte
