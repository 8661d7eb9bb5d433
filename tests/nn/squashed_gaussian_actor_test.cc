// The actor's action box: samples and the deterministic action land in the
// box, the log-density shifts by the box's log-volume and LogProb inverts
// the map; the unit box is bit-identical to no box. The fused sample and
// its gradients against the same formulas in plain tensor operations.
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

// The sample, its log density and their gradients with respect to every
// weight, against the textbook operations on the same network output and
// noise; some log stds are pushed past each end of the clamp.
TEST(SquashedGaussianActorTest, FusedSampleMatchesTheOperationsAndTheirGrads) {
  for (const std::vector<int64_t>& lead :
       {std::vector<int64_t>{6}, std::vector<int64_t>{2, 3}}) {
    SquashedGaussianActor actor = MakeActor(8);
    actor->train();
    auto net = std::dynamic_pointer_cast<torch::nn::SequentialImpl>(
        actor->named_children()["net"]);
    ASSERT_NE(net, nullptr);
    {
      torch::NoGradGuard no_grad;
      auto last = net->ptr(net->size() - 1)->as<torch::nn::Linear>();
      last->bias.copy_(torch::tensor({0.1f, -0.2f, 0.3f, 4.0f, -9.0f, 0.5f}));
    }
    std::vector<int64_t> shape = lead;
    shape.push_back(5);
    const torch::Tensor x = torch::randn(shape);
    const torch::Tensor w_action = torch::randn(lead).unsqueeze(-1);
    auto gen = at::make_generator<at::CPUGeneratorImpl>(11);
    const ActorOutput got = actor->forward(x, gen);

    // the same noise, the same formulas, op by op
    auto gen2 = at::make_generator<at::CPUGeneratorImpl>(11);
    auto out = net->forward(x);
    auto mean = out.narrow(-1, 0, 3);
    auto log_std = out.narrow(-1, 3, 3).clamp(-5.0, 2.0);
    std::vector<int64_t> noise = lead;
    noise.push_back(3);
    auto eps = at::randn(noise, gen2, out.options());
    auto u = mean + log_std.exp() * eps;
    auto action = torch::tanh(u);
    auto log_prob = (-0.5 * eps.pow(2) - log_std - 0.5 * std::log(2.0 * M_PI) -
                     2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u)))
                        .sum(-1, true);
    EXPECT_TRUE(torch::allclose(got.action, action, 1e-5, 1e-6));
    EXPECT_TRUE(torch::allclose(got.log_prob, log_prob, 1e-5, 1e-5));

    // each output alone and both together
    for (int use : {1, 2, 3}) {
      SCOPED_TRACE(use);
      auto loss = [&](const torch::Tensor& a, const torch::Tensor& lp) {
        torch::Tensor l = torch::zeros({});
        if (use & 1) l = l + (a * w_action).sum();
        if (use & 2) l = l + (lp * 0.7).sum();
        return l;
      };
      auto params = actor->parameters();
      auto want = torch::autograd::grad({loss(action, log_prob)}, params,
                                        /*grad_outputs=*/{},
                                        /*retain_graph=*/true);
      auto again =
          actor->forward(x, at::make_generator<at::CPUGeneratorImpl>(11));
      auto have =
          torch::autograd::grad({loss(again.action, again.log_prob)}, params);
      for (size_t i = 0; i < params.size(); ++i) {
        EXPECT_TRUE(torch::allclose(have[i], want[i], 1e-4, 1e-5)) << i;
      }
    }
  }
}

}  // namespace
}  // namespace vte
