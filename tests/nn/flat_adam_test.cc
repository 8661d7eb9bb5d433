// FlatAdam against torch::optim::Adam: the same trajectory of weights, the
// same archive both ways, and the flat buffers surviving what callers do to
// parameters and gradients (Module::load, replaced or missing gradients).
#include "vte/nn/flat_adam.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "vte/nn/mlp.h"

namespace vte {
namespace {

using torch::optim::AdamOptions;

torch::nn::Sequential Net(uint64_t seed) {
  torch::manual_seed(seed);
  return MakeMlp(7, {16, 16}, 3);
}

// One regression step on batch `k` (fixed data per k).
void Step(torch::nn::Sequential& net, torch::optim::Optimizer& opt, int k) {
  torch::manual_seed(100 + k);
  const torch::Tensor x = torch::randn({32, 7});
  const torch::Tensor y = torch::randn({32, 3});
  opt.zero_grad();
  (net->forward(x) - y).pow(2).mean().backward();
  opt.step();
}

double MaxDiff(const torch::nn::Sequential& a, const torch::nn::Sequential& b) {
  double d = 0.0;
  auto pa = a->parameters(), pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i) {
    d = std::max(d, (pa[i] - pb[i]).abs().max().item<double>());
  }
  return d;
}

std::string Saved(const torch::optim::Optimizer& opt) {
  torch::serialize::OutputArchive archive;
  opt.save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

void LoadInto(torch::optim::Optimizer& opt, const std::string& bytes) {
  std::istringstream in(bytes);
  torch::serialize::InputArchive archive;
  archive.load_from(in);
  opt.load(archive);
}

class FlatAdamTest : public ::testing::TestWithParam<AdamOptions> {};

TEST_P(FlatAdamTest, FollowsTorchAdamStepForStep) {
  auto plain = Net(1), flat = Net(1);
  torch::optim::Adam reference(plain->parameters(), GetParam());
  FlatAdam fused(flat->parameters(), GetParam());
  for (int k = 0; k < 50; ++k) {
    Step(plain, reference, k);
    Step(flat, fused, k);
  }
  EXPECT_GT(MaxDiff(plain, Net(1)), 1e-3);  // it moved
  EXPECT_LT(MaxDiff(plain, flat), 2e-6);
}

TEST_P(FlatAdamTest, ArchivesLoadEitherWay) {
  auto plain = Net(2), flat = Net(2);
  torch::optim::Adam reference(plain->parameters(), GetParam());
  FlatAdam fused(flat->parameters(), GetParam());
  for (int k = 0; k < 10; ++k) {
    Step(plain, reference, k);
    Step(flat, fused, k);
  }
  // each continues from the other's moments and step count
  const std::string from_plain = Saved(reference);
  const std::string from_flat = Saved(fused);
  auto plain2 = Net(3), flat2 = Net(3);
  {
    torch::NoGradGuard no_grad;
    auto src = flat->parameters(), dst = plain2->parameters();
    for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
    src = plain->parameters();
    dst = flat2->parameters();
    for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
  }
  torch::optim::Adam reference2(plain2->parameters(), GetParam());
  FlatAdam fused2(flat2->parameters(), GetParam());
  LoadInto(reference2, from_flat);
  LoadInto(fused2, from_plain);
  for (int k = 10; k < 20; ++k) {
    Step(plain, reference, k);
    Step(flat2, fused2, k);
    Step(flat, fused, k);
    Step(plain2, reference2, k);
  }
  EXPECT_LT(MaxDiff(plain, flat2), 2e-6);
  EXPECT_LT(MaxDiff(flat, plain2), 2e-6);
}

INSTANTIATE_TEST_SUITE_P(
    Options, FlatAdamTest,
    ::testing::Values(AdamOptions(1e-2), AdamOptions(3e-3).amsgrad(true),
                      AdamOptions(1e-2).weight_decay(0.1).betas({0.8, 0.99})),
    [](const ::testing::TestParamInfo<AdamOptions>& info) {
      return info.index == 0   ? std::string("Plain")
             : info.index == 1 ? std::string("Amsgrad")
                               : std::string("WeightDecayAndBetas");
    });

TEST(FlatAdamBuffersTest, GradientsAccumulateInTheFlatBufferInPlace) {
  auto net = Net(4);
  FlatAdam opt(net->parameters(), AdamOptions(1e-2));
  const float* begin = opt.flat_grad().data_ptr<float>();
  const float* end = begin + opt.numel();
  for (int k = 0; k < 3; ++k) Step(net, opt, k);
  double norm = 0.0;
  for (const torch::Tensor& p : net->parameters()) {
    ASSERT_TRUE(p.grad().defined());
    const float* g = p.grad().data_ptr<float>();
    EXPECT_TRUE(g >= begin && g < end);  // not a fresh tensor
    norm += p.grad().pow(2).sum().item<double>();
  }
  EXPECT_GT(norm, 0.0);
  EXPECT_NEAR(opt.flat_grad().pow(2).sum().item<double>(), norm, 1e-6 * norm);
}

TEST(FlatAdamBuffersTest, ReboundParametersAndGradientsAreTakenBack) {
  auto plain = Net(5), flat = Net(5);
  torch::optim::Adam reference(plain->parameters(), AdamOptions(1e-2));
  FlatAdam fused(flat->parameters(), AdamOptions(1e-2));
  Step(plain, reference, 0);
  Step(flat, fused, 0);
  // Module::load rebinds every parameter to the archive's tensors
  std::stringstream weights;
  torch::save(plain, weights);
  torch::load(flat, weights);
  EXPECT_LT(MaxDiff(plain, flat), 1e-7);
  for (int k = 1; k < 5; ++k) {
    Step(plain, reference, k);
    Step(flat, fused, k);
  }
  EXPECT_LT(MaxDiff(plain, flat), 2e-6);

  // a gradient assigned (not accumulated) is used, then re-bound
  auto params = flat->parameters();
  const torch::Tensor before = params[0].detach().clone();
  params[0].mutable_grad() = torch::ones_like(params[0]);
  for (size_t i = 1; i < params.size(); ++i)
    params[i].mutable_grad() = torch::Tensor();
  fused.step();
  EXPECT_GT((params[0] - before).abs().min().item<double>(), 0.0);
  const float* g = params[0].grad().data_ptr<float>();
  EXPECT_EQ(g, fused.flat_grad().data_ptr<float>());
}

TEST(FlatAdamBuffersTest, RefusesWhatItCannotFlatten) {
  auto net = Net(6);
  auto params = net->parameters();
  params.push_back(params[0]);
  EXPECT_THROW(FlatAdam(params, AdamOptions()), std::invalid_argument);
  EXPECT_THROW(FlatAdam({torch::zeros({3}, torch::kDouble)}, AdamOptions()),
               std::invalid_argument);
}

}  // namespace
}  // namespace vte
