// ForwardRowByRow (the serving path's matrix-vector MLP forward) against
// the module's own forward, and the actor's DeterministicInference against
// Deterministic, for a few rows and for more than kRowByRowMaxRows.
#include "vte/nn/mlp.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "vte/nn/squashed_gaussian_actor.h"

namespace vte {
namespace {

void ExpectClose(const torch::Tensor& got, const torch::Tensor& want) {
  ASSERT_EQ(got.sizes(), want.sizes());
  const double err = (got - want).abs().max().item<double>();
  const double scale = std::max(1.0, want.abs().max().item<double>());
  EXPECT_LE(err, 1e-5 * scale);
}

TEST(MlpTest, RowByRowForwardEqualsTheModuleForward) {
  torch::manual_seed(3);
  torch::InferenceMode guard;
  for (Activation act : {Activation::kReLU, Activation::kTanh}) {
    torch::nn::Sequential net = MakeMlp(27, {256, 256}, 12, act);
    net->eval();
    for (int64_t rows : {1, 2, 4, 7}) {
      SCOPED_TRACE(rows);
      const torch::Tensor x = torch::randn({rows, 27});
      ExpectClose(ForwardRowByRow(net, x), net->forward(x));
    }
  }
}

TEST(MlpTest, DeterministicInferenceEqualsDeterministic) {
  torch::manual_seed(4);
  torch::InferenceMode guard;
  SquashedGaussianActor actor(21, 6, std::vector<int64_t>{64, 64});
  actor->eval();
  for (int64_t rows :
       {int64_t{1}, int64_t{3}, kRowByRowMaxRows, kRowByRowMaxRows + 5}) {
    SCOPED_TRACE(rows);
    const torch::Tensor x = torch::randn({rows, 21});
    const torch::Tensor a = actor->DeterministicInference(x);
    EXPECT_EQ(a.sizes(), (std::vector<int64_t>{rows, 6}));
    ExpectClose(a, actor->Deterministic(x));
  }
}

}  // namespace
}  // namespace vte
