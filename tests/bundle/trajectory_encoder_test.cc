// The trajectory encoder of every manifest kind, loaded from a tiny exported
// bundle by LoadTrajectoryEncoder: it embeds as its freshly seeded modules
// do, counts encoded steps by the manifest's preprocessing, answers the
// decoder methods exactly when the kind has a decoder, warms up on the
// synthetic trajectory, and refuses manifests it cannot load.
#include "vte/bundle/trajectory_encoder.h"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/bundle/bundle_fixture.h"
#include "vte/models/trajectory_batch.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

const testing::TinyDims kDims{};

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/trajectory_encoder_test_" +
                        name + "_" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(d, ec);
  fs::create_directories(d);
  return d;
}

struct Traj {
  std::vector<float> obs, act, rewards;
  int64_t steps = 0;
  TrajectoryInput input() const { return {obs, act, steps, rewards}; }
  TrajectoryView view() const { return {obs, act, steps}; }
};

Traj RandomTraj(int64_t steps, uint64_t seed) {
  torch::manual_seed(seed);
  Traj t;
  t.steps = steps;
  auto o = torch::randn({steps, kDims.obs});
  auto a = torch::rand({steps, kDims.act}) * 2 - 1;
  auto r = torch::rand({steps}) * 3;
  t.obs.assign(o.data_ptr<float>(), o.data_ptr<float>() + o.numel());
  t.act.assign(a.data_ptr<float>(), a.data_ptr<float>() + a.numel());
  t.rewards.assign(r.data_ptr<float>(), r.data_ptr<float>() + r.numel());
  return t;
}

TrajectoryBatch PackAsTheManifest(const testing::BundleModules& mod,
                                  const std::vector<Traj>& trajs) {
  std::vector<TrajectoryView> views;
  for (const auto& t : trajs) views.push_back(t.view());
  return PackTrajectories(views, kDims.obs, kDims.act,
                          mod.manifest.preprocessing(),
                          &mod.manifest.observation_stats());
}

// The posterior mean and log-variance straight from the modules.
std::pair<torch::Tensor, torch::Tensor> ModuleEmbedding(
    testing::BundleModules& mod, const std::vector<Traj>& trajs) {
  torch::NoGradGuard no_grad;
  const TrajectoryBatch b = PackAsTheManifest(mod, trajs);
  switch (mod.manifest.encoder()) {
    case ModelManifest::VTE: {
      const auto s = mod.love->Extract(b);
      const auto q = mod.vte->Encode(
          SkillLogitFeatures(s.skill_logits, s.boundary_logits), b.mask);
      return {q.mu, q.logvar};
    }
    case ModelManifest::VTE_MLP: {
      const auto q = mod.vte->Encode(ObsActionFeatures(b), b.mask);
      return {q.mu, q.logvar};
    }
    case ModelManifest::SKILL_POOLING: {
      const auto mu =
          SkillPoolingEmbedding(mod.love->Extract(b).skill_logits, b.mask);
      return {mu, torch::zeros_like(mu)};
    }
    default: {  // GCPC reads each trajectory's return, GCPC-NR none
      std::vector<float> returns;
      for (const auto& t : trajs) {
        double sum = 0;
        for (float r : t.rewards) sum += r;
        returns.push_back(static_cast<float>(sum));
      }
      const auto mu = mod.gcpc->Embed(b.obs, b.mask, torch::tensor(returns));
      return {mu, torch::zeros_like(mu)};
    }
  }
}

void ExpectNear(const torch::Tensor& got, const torch::Tensor& want) {
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_LE((got - want).abs().max().item<float>(), 1e-5);
}

class TrajectoryEncoderTest
    : public ::testing::TestWithParam<ModelManifest::Encoder> {
 protected:
  void SetUp() override {
    root_ = FreshDir(ModelManifest::Encoder_Name(GetParam()));
    int64_t version = 0;
    mod_ = testing::MakeAndExportBundle(GetParam(), /*iq_policy=*/false, root_,
                                        "m", &version, kDims);
    ASSERT_EQ(version, 1);
    dir_ = root_ + "/m/1";
    auto manifest = ReadTextProto<ModelManifest>(dir_ + "/manifest.pbtxt");
    ASSERT_TRUE(manifest.ok()) << manifest.status();
    manifest_ = *manifest;
  }

  bool HasDecoder() const {
    return GetParam() == ModelManifest::VTE ||
           GetParam() == ModelManifest::VTE_MLP;
  }

  std::string root_, dir_;
  testing::BundleModules mod_;
  ModelManifest manifest_;
};

TEST_P(TrajectoryEncoderTest, LoadsAndEmbedsAsItsModules) {
  auto encoder = LoadTrajectoryEncoder(manifest_, dir_);
  ASSERT_TRUE(encoder.ok()) << encoder.status();
  const std::vector<Traj> trajs = {RandomTraj(5, 1), RandomTraj(17, 2)};
  std::vector<TrajectoryInput> inputs;
  for (const auto& t : trajs) inputs.push_back(t.input());
  auto q = (*encoder)->Embed(inputs);
  ASSERT_TRUE(q.ok()) << q.status();
  const auto [mu, logvar] = ModuleEmbedding(mod_, trajs);
  ASSERT_EQ(q->mu.size(1), manifest_.embedding_dim());
  ExpectNear(q->mu, mu);
  ExpectNear(q->logvar, logvar);

  // time_stride 2 and max_steps 6
  EXPECT_EQ((*encoder)->EncodedSteps(5), 3);
  EXPECT_EQ((*encoder)->EncodedSteps(17), 6);

  // the warm-up trajectory: 4 steps at the observation mean
  auto warm = (*encoder)->WarmUp();
  ASSERT_TRUE(warm.ok()) << warm.status();
  Traj synthetic;
  synthetic.steps = 4;
  for (int t = 0; t < 4; ++t)
    for (int d = 0; d < kDims.obs; ++d)
      synthetic.obs.push_back(manifest_.observation_stats().mean(d));
  synthetic.act.assign(4 * kDims.act, 0.0f);
  synthetic.rewards.assign(4, 0.0f);
  ExpectNear(*warm, ModuleEmbedding(mod_, {synthetic}).first);

  // a trajectory that does not fit the manifest is refused
  Traj bad = trajs[0];
  bad.obs.pop_back();
  EXPECT_EQ((*encoder)->Embed({bad.input()}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_P(TrajectoryEncoderTest, DecoderMethodsAnswerExactlyWhenTheKindHasOne) {
  auto encoder = LoadTrajectoryEncoder(manifest_, dir_);
  ASSERT_TRUE(encoder.ok()) << encoder.status();
  const std::vector<Traj> trajs = {RandomTraj(5, 3), RandomTraj(9, 4)};
  std::vector<TrajectoryInput> inputs;
  for (const auto& t : trajs) inputs.push_back(t.input());
  const torch::Tensor e = ModuleEmbedding(mod_, trajs).first.contiguous();
  const std::vector<float> flat(e.data_ptr<float>(),
                                e.data_ptr<float>() + e.numel());
  const torch::Tensor obs = torch::randn({2, kDims.obs});
  auto ll = (*encoder)->ActionLogLikelihood(inputs, flat);
  auto act =
      (*encoder)->DecoderAct(obs, e, /*deterministic=*/true, c10::nullopt);
  if (!HasDecoder()) {
    EXPECT_EQ(ll.status().code(), absl::StatusCode::kUnimplemented);
    EXPECT_NE(ll.status().message().find("no VTE decoder"), std::string::npos)
        << ll.status();
    EXPECT_EQ(act.status().code(), absl::StatusCode::kUnimplemented);
    return;
  }
  ASSERT_TRUE(ll.ok()) << ll.status();
  ASSERT_TRUE(act.ok()) << act.status();
  torch::NoGradGuard no_grad;
  const TrajectoryBatch b = PackAsTheManifest(mod_, trajs);
  const torch::Tensor per_step = mod_.vte->DecoderLogProb(
      b.obs, e.unsqueeze(1).expand({-1, b.steps(), -1}), b.act);
  ExpectNear(*ll, MaskedMean(per_step.unsqueeze(-1), b.mask).reshape({-1}));
  ExpectNear(*act, mod_.vte->Act(obs, e, /*deterministic=*/true));
  // one embedding per trajectory
  EXPECT_EQ((*encoder)
                ->ActionLogLikelihood(inputs, absl::MakeConstSpan(flat).subspan(
                                                  0, manifest_.embedding_dim()))
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_P(TrajectoryEncoderTest, MissingWeightFileOrUnsetEncoderIsRefused) {
  const std::vector<std::string> roles = EncoderFileRoles(manifest_);
  ASSERT_FALSE(roles.empty());
  for (const std::string& role : roles) {
    ModelManifest m = manifest_;
    m.mutable_files()->erase(role);
    auto encoder = LoadTrajectoryEncoder(m, dir_);
    EXPECT_EQ(encoder.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(encoder.status().message().find("files[" + role + "]"),
              std::string::npos)
        << encoder.status();
  }
  ModelManifest unset = manifest_;
  unset.clear_encoder();
  EXPECT_TRUE(EncoderFileRoles(unset).empty());
  auto encoder = LoadTrajectoryEncoder(unset, dir_);
  EXPECT_EQ(encoder.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(encoder.status().message().find("encoder"), std::string::npos)
      << encoder.status();
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, TrajectoryEncoderTest,
    ::testing::Values(ModelManifest::VTE, ModelManifest::VTE_MLP,
                      ModelManifest::SKILL_POOLING, ModelManifest::GCPC,
                      ModelManifest::GCPC_NR),
    [](const auto& info) { return ModelManifest::Encoder_Name(info.param); });

TEST(GcpcTrajectoryEncoderTest, OnlyGcpcNeedsAndReadsTheRewards) {
  for (const auto kind : {ModelManifest::GCPC, ModelManifest::GCPC_NR}) {
    const std::string root = FreshDir("rewards");
    int64_t version = 0;
    testing::MakeAndExportBundle(kind, false, root, "m", &version, kDims);
    const std::string dir = root + "/m/" + std::to_string(version);
    auto manifest = ReadTextProto<ModelManifest>(dir + "/manifest.pbtxt");
    ASSERT_TRUE(manifest.ok()) << manifest.status();
    auto encoder = LoadTrajectoryEncoder(*manifest, dir);
    ASSERT_TRUE(encoder.ok()) << encoder.status();
    const Traj t = RandomTraj(7, 5);
    Traj more = t;
    for (float& r : more.rewards) r += 50.0f;
    Traj none = t;
    none.rewards.clear();
    auto base = (*encoder)->Embed({t.input()});
    auto raised = (*encoder)->Embed({more.input()});
    auto without = (*encoder)->Embed({none.input()});
    ASSERT_TRUE(base.ok() && raised.ok()) << base.status() << raised.status();
    const float change = (base->mu - raised->mu).abs().max().item<float>();
    if (kind == ModelManifest::GCPC) {
      EXPECT_GT(change, 1e-5);
      EXPECT_EQ(without.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_NE(without.status().message().find("rewards"), std::string::npos)
          << without.status();
    } else {
      EXPECT_EQ(change, 0.0f);
      ASSERT_TRUE(without.ok()) << without.status();
      EXPECT_TRUE(torch::equal(without->mu, base->mu));
    }
  }
}

}  // namespace
}  // namespace vte
