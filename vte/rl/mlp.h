// The multilayer perceptron every model here is built from.
#ifndef VTE_RL_MLP_H_
#define VTE_RL_MLP_H_

#include <torch/torch.h>

#include <vector>

namespace vte {

enum class Activation { kReLU, kELU, kGELU, kTanh };

// Linear layers in_dim -> hidden[0] -> ... -> out_dim with `act` between them
// (none after the last). Submodules are named "0", "1", ... (checkpoint keys).
torch::nn::Sequential MakeMlp(int64_t in_dim,
                              const std::vector<int64_t>& hidden,
                              int64_t out_dim,
                              Activation act = Activation::kReLU);

// `layers` copies of `width`.
std::vector<int64_t> Hidden(int layers, int64_t width);

}  // namespace vte

#endif  // VTE_RL_MLP_H_
