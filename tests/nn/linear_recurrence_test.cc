// LinearRecurrence against the same recurrence as a loop of tensor
// operations: values and both gradients.
#include "vte/nn/linear_recurrence.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

namespace vte {
namespace {

torch::Tensor LoopRecurrence(const torch::Tensor& x, const torch::Tensor& g) {
  std::vector<torch::Tensor> steps;
  auto a = torch::zeros({x.size(0), x.size(2)});
  for (int64_t t = 0; t < x.size(1); ++t) {
    a = x.select(1, t) + g.select(1, t).unsqueeze(-1) * a;
    steps.push_back(a);
  }
  return torch::stack(steps, 1);
}

TEST(LinearRecurrenceTest, ValuesAndGradientsMatchTheLoop) {
  torch::manual_seed(2);
  const torch::Tensor x0 = torch::randn({3, 9, 5});
  // gates in {0, 1} (LOVE's copies) and in between
  const torch::Tensor g0 = torch::cat(
      {(torch::rand({2, 9}) > 0.5).to(torch::kFloat), torch::rand({1, 9})});
  const torch::Tensor w = torch::randn({3, 9, 5});
  auto run = [&](bool fused) {
    auto x = x0.clone().requires_grad_(true);
    auto g = g0.clone().requires_grad_(true);
    auto a = fused ? LinearRecurrence(x, g) : LoopRecurrence(x, g);
    (a * w).sum().backward();
    return std::vector<torch::Tensor>{a.detach(), x.grad(), g.grad()};
  };
  const auto want = run(false), got = run(true);
  for (size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_TRUE(torch::allclose(got[i], want[i], 1e-5, 1e-6));
    EXPECT_GT(want[i].abs().max().item<double>(), 0.1);
  }
}

}  // namespace
}  // namespace vte
