// The multilayer perceptron every model here is built from.
#ifndef VTE_NN_MLP_H_
#define VTE_NN_MLP_H_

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

// `net` (a MakeMlp) on the rows of x [N, in_dim], every Linear computed as
// one matrix-vector product per row: for a handful of rows OpenBLAS's gemm
// packs the whole weight matrix on every call (one row through a 256x256
// layer: ~20 us as a gemm, ~4 us as a gemv on the reference machine).
// Equal to net->forward(x) up to float rounding. For inference.
torch::Tensor ForwardRowByRow(torch::nn::Sequential& net,
                              const torch::Tensor& x);

// Up to this many rows ForwardRowByRow beats net->forward (measured: a gemm
// of 1 to 4 rows costs about the same as of one).
inline constexpr int64_t kRowByRowMaxRows = 4;

// `layers` copies of `width`.
std::vector<int64_t> Hidden(int layers, int64_t width);

}  // namespace vte

#endif  // VTE_NN_MLP_H_
