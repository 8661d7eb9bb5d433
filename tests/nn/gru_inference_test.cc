// GruForwardInference against torch::gru on the same weights: every path
// (matrix-vector and matrix state products, scalar and vectorised gates).
#include "vte/nn/gru_inference.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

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

}  // namespace
}  // namespace vte
