// The fused GRUs against torch::gru on the same weights: the inference
// forward on every path (matrix-vector and matrix state products, scalar and
// vectorised gates), the training function's outputs and the gradients of
// the input and of all four weights.
#include "vte/nn/fused_gru.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

namespace vte {
namespace {

TEST(GruInferenceTest, EqualsTorchGruForEveryBatchSize) {
  torch::manual_seed(5);
  torch::NoGradGuard no_grad;
  const int64_t in = 12, hidden = 32;
  torch::nn::GRU gru(torch::nn::GRUOptions(in, hidden).batch_first(true));
  const std::vector<torch::Tensor> w = gru->all_weights();
  // 1 and 3 rows: matrix-vector products and scalar gates; 20: a matrix
  // product and scalar gates; 80 (2560 values a step): vectorised gates
  for (int64_t batch : {1, 3, 20, 80}) {
    SCOPED_TRACE(batch);
    const torch::Tensor x = torch::randn({batch, 17, in});
    const torch::Tensor want =
        std::get<0>(torch::gru(x, torch::zeros({1, batch, hidden}), w, true, 1,
                               0.0, false, false, true));
    const torch::Tensor got = GruForwardInference(x, w[0], w[1], w[2], w[3]);
    ASSERT_EQ(got.sizes(), want.sizes());
    EXPECT_LT((got - want).abs().max().item<double>(), 2e-6);
    EXPECT_GT(want.abs().max().item<double>(), 0.1);
  }
}

TEST(GruTrainingTest, OutputsAndGradientsEqualTorchGru) {
  torch::manual_seed(9);
  const int64_t in = 6, hidden = 8;
  torch::nn::GRU gru(torch::nn::GRUOptions(in, hidden).batch_first(true));
  for (int64_t batch : {1, 4}) {
    SCOPED_TRACE(batch);
    const torch::Tensor x0 = torch::randn({batch, 11, in});
    const torch::Tensor w = torch::randn({batch, 11, hidden});
    auto run = [&](bool fused) {
      auto x = x0.clone().requires_grad_(true);
      std::vector<torch::Tensor> p = gru->all_weights();
      for (auto& t : p) t.mutable_grad() = torch::Tensor();
      torch::Tensor y =
          fused ? GruForwardTraining(x, p[0], p[1], p[2], p[3])
                : std::get<0>(torch::gru(x, torch::zeros({1, batch, hidden}), p,
                                         true, 1, 0.0, true, false, true));
      (y * w).sum().backward();
      std::vector<torch::Tensor> out = {y.detach(), x.grad()};
      for (auto& t : p) out.push_back(t.grad().clone());
      return out;
    };
    const auto want = run(false), got = run(true);
    for (size_t i = 0; i < want.size(); ++i) {
      SCOPED_TRACE(i);
      ASSERT_EQ(got[i].sizes(), want[i].sizes());
      EXPECT_TRUE(torch::allclose(got[i], want[i], 1e-4, 1e-5));
      EXPECT_GT(want[i].abs().max().item<double>(), 1e-2);
    }
  }
}

}  // namespace
}  // namespace vte
