// The actor's action box: samples and the deterministic action land in the
// box, the log-density shifts by the box's log-volume and LogProb inverts
// the map; the unit box is bit-identical to no box.
#include "vte/nn/squashed_gaussian_actor.h"

#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace vte {
namespace {

SquashedGaussianActor MakeActor(uint64_t seed) {
  torch::manual_seed(seed);
  SquashedGaussianActor actor(5, 3, std::vector<int64_t>{16, 16});
  actor->eval();
  return actor;
}

TEST(SquashedGaussianActorTest, ActionsLandInTheBox) {
  SquashedGaussianActor unit = MakeActor(1), boxed = MakeActor(1);
  boxed->SetActionBox({-2.0, 0.0, -0.4}, {2.0, 1.0, 0.4});
  ASSERT_FALSE(boxed->unit_box());
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({64, 5});
  at::Generator g1 = at::make_generator<at::CPUGeneratorImpl>(9);
  at::Generator g2 = at::make_generator<at::CPUGeneratorImpl>(9);
  const ActorOutput u = unit->forward(x, g1);
  const ActorOutput b = boxed->forward(x, g2);
  const torch::Tensor scale = torch::tensor({2.0f, 0.5f, 0.4f});
  const torch::Tensor bias = torch::tensor({0.0f, 0.5f, 0.0f});
  EXPECT_TRUE(torch::allclose(b.action, u.action * scale + bias, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(b.mean, u.mean * scale + bias, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(boxed->Deterministic(x), b.mean, 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(boxed->DeterministicInference(x.narrow(0, 0, 2)),
                              b.mean.narrow(0, 0, 2), 1e-5, 1e-5));
  // entries beyond [-1, 1] do occur (the box is used, not clipped into)
  EXPECT_GT(b.action.select(1, 0).abs().max().item<float>(), 1.0f);
  EXPECT_LE(b.action.select(1, 0).abs().max().item<float>(), 2.0f);
  EXPECT_GE(b.action.select(1, 1).min().item<float>(), 0.0f);
  EXPECT_LE(b.action.select(1, 2).abs().max().item<float>(), 0.4f);
  // the density of a scaled variable: log p_b = log p_u - sum log scale
  const double shift = std::log(2.0) + std::log(0.5) + std::log(0.4);
  EXPECT_TRUE(torch::allclose(b.log_prob, u.log_prob - shift, 1e-5, 1e-5));
  // LogProb maps the box back (what BC losses evaluate)
  EXPECT_TRUE(
      torch::allclose(boxed->LogProb(x, b.action), b.log_prob, 1e-3, 1e-3));
}

TEST(SquashedGaussianActorTest, TheUnitBoxIsBitIdenticalToNoBox) {
  SquashedGaussianActor plain = MakeActor(2), unit = MakeActor(2);
  unit->SetActionBox({-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0});
  EXPECT_TRUE(unit->unit_box());
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::randn({8, 5});
  at::Generator g1 = at::make_generator<at::CPUGeneratorImpl>(3);
  at::Generator g2 = at::make_generator<at::CPUGeneratorImpl>(3);
  const ActorOutput a = plain->forward(x, g1), b = unit->forward(x, g2);
  EXPECT_TRUE(torch::equal(a.action, b.action));
  EXPECT_TRUE(torch::equal(a.log_prob, b.log_prob));
}

TEST(SquashedGaussianActorTest, AWrongBoxIsRefused) {
  SquashedGaussianActor actor = MakeActor(3);
  EXPECT_THROW(actor->SetActionBox({-1.0}, {1.0}), std::invalid_argument);
  EXPECT_THROW(actor->SetActionBox({-1.0, 1.0, 0.0}, {1.0, 1.0, 1.0}),
               std::invalid_argument);
  actor->SetActionBox({-2.0, -2.0, -2.0}, {2.0, 2.0, 2.0});
  actor->SetActionBox({}, {});
  EXPECT_TRUE(actor->unit_box());
}

}  // namespace
}  // namespace vte
