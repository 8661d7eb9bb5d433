// GCPC / GCPC-NR: shapes, masking invariance, the return input, the
// reconstruction objective learning on a toy set, save/load identity, and a
// tiny training run (resumable, with its manifest and policy).
#include "vte/models/gcpc.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>

#include "vte/models/gcpc_training.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::GcpcConfig;

constexpr int64_t kObs = 5;

GcpcConfig TinyConfig(bool use_return) {
  GcpcConfig c;
  c.set_model_width(16);
  c.set_layers(2);
  c.set_heads(2);
  c.set_ffn_width(32);
  c.set_dropout(0.1);
  c.set_decoder_layers(1);
  c.set_num_slots(4);
  c.set_slot_dim(2);
  c.set_mask_ratio(0.5);
  c.set_use_return(use_return);
  c.set_lr(3e-3);
  c.set_grad_clip(1.0);
  c.set_batch_trajectories(8);
  c.set_epochs(3);
  c.set_min_improvement(0.0);
  c.set_patience(10);
  c.set_seed(3);
  c.set_policy_hidden(16);
  c.set_policy_layers(2);
  c.set_policy_lr(1e-3);
  c.set_policy_steps(20);
  c.set_policy_batch(32);
  return c;
}

Gcpc MakeModel(bool use_return) {
  torch::manual_seed(7);
  Gcpc m(TinyConfig(use_return), GcpcDims{kObs, 2});
  m->SetReturnStats(100.0, 50.0);
  m->eval();
  return m;
}

torch::Tensor LengthMask(const std::vector<int64_t>& lengths, int64_t t) {
  auto mask =
      torch::zeros({static_cast<int64_t>(lengths.size()), t}, torch::kBool);
  for (size_t i = 0; i < lengths.size(); ++i)
    mask.index_put_(
        {static_cast<int64_t>(i), torch::indexing::Slice(0, lengths[i])}, true);
  return mask;
}

TEST(GcpcTest, ValidatesItsConfigNamingTheField) {
  GcpcConfig c = TinyConfig(true);
  EXPECT_TRUE(ValidateGcpcConfig(c).ok());
  c.set_heads(3);  // does not divide 16
  EXPECT_NE(ValidateGcpcConfig(c).message().find("GcpcConfig.heads"),
            std::string::npos);
  c = TinyConfig(true);
  c.set_mask_ratio(1.0);
  EXPECT_NE(ValidateGcpcConfig(c).message().find("GcpcConfig.mask_ratio"),
            std::string::npos);
  EXPECT_EQ(GcpcEmbeddingDim(TinyConfig(true)), 8);
}

TEST(GcpcTest, Shapes) {
  Gcpc m = MakeModel(true);
  torch::NoGradGuard no_grad;
  auto obs = torch::randn({3, 9, kObs});
  auto mask = LengthMask({9, 4, 1}, 9);
  auto returns = torch::tensor({10.0f, 200.0f, -5.0f});
  EXPECT_EQ(m->EncodeSlots(obs, mask, returns).sizes(),
            (std::vector<int64_t>{3, 4, 2}));
  auto e = m->Embed(obs, mask, returns);
  EXPECT_EQ(e.sizes(), (std::vector<int64_t>{3, 8}));
  EXPECT_TRUE(torch::isfinite(e).all().item<bool>());
  EXPECT_EQ(m->Decode(m->EncodeSlots(obs, mask, returns), mask).sizes(),
            (std::vector<int64_t>{3, 9, kObs}));
  const GcpcLossTerms t =
      m->Loss(obs, mask, GcpcImpl::SampleVisible(mask, 0.5), returns);
  EXPECT_EQ(t.loss.dim(), 0);
  EXPECT_EQ(t.hidden.item<int64_t>(), 4 + 2 + 0);  // floor(len / 2), len 1: 0
}

TEST(GcpcTest, SampleVisibleHidesTheRatioOfValidStepsOnly) {
  auto mask = LengthMask({10, 3, 1, 7}, 10);
  auto gen = at::detail::createCPUGenerator(5);
  auto visible = GcpcImpl::SampleVisible(mask, 0.6, gen);
  EXPECT_FALSE(visible.logical_and(mask.logical_not()).any().item<bool>());
  const std::vector<int64_t> want_visible = {4, 2, 1,
                                             3};  // len - floor(.6 len)
  for (int64_t i = 0; i < 4; ++i)
    EXPECT_EQ(visible[i].sum().item<int64_t>(), want_visible[i]) << i;
  // seeded: the same generator state gives the same mask
  auto again =
      GcpcImpl::SampleVisible(mask, 0.6, at::detail::createCPUGenerator(5));
  EXPECT_TRUE(torch::equal(visible, again));
}

TEST(GcpcTest, PaddingChangesNoOutputInEvalMode) {
  Gcpc m = MakeModel(true);
  torch::NoGradGuard no_grad;
  auto obs = torch::randn({2, 6, kObs});
  auto mask = LengthMask({6, 3}, 6);
  auto returns = torch::tensor({50.0f, 150.0f});
  auto e = m->Embed(obs, mask, returns);
  auto recon = m->Decode(m->EncodeSlots(obs, mask, returns), mask);
  // append 5 padded steps full of junk, and change the padding already there
  auto padded = torch::cat({obs, 1e3 * torch::randn({2, 5, kObs})}, 1);
  padded.index_put_({1, torch::indexing::Slice(3, 6)},
                    -7e2 * torch::ones({3, kObs}));
  auto padded_mask = torch::cat({mask, torch::zeros({2, 5}, torch::kBool)}, 1);
  auto e2 = m->Embed(padded, padded_mask, returns);
  EXPECT_TRUE(torch::allclose(e, e2, 1e-5, 1e-5));
  auto recon2 =
      m->Decode(m->EncodeSlots(padded, padded_mask, returns), padded_mask);
  EXPECT_TRUE(torch::allclose(recon.index({0}),
                              recon2.index({0, torch::indexing::Slice(0, 6)}),
                              1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(recon.index({1, torch::indexing::Slice(0, 3)}),
                              recon2.index({1, torch::indexing::Slice(0, 3)}),
                              1e-5, 1e-5));
  // each row alone gives what it gives in the batch
  auto alone = m->Embed(
      obs.index({torch::indexing::Slice(1, 2), torch::indexing::Slice(0, 3)}),
      LengthMask({3}, 3), returns.index({torch::indexing::Slice(1, 2)}));
  EXPECT_TRUE(torch::allclose(alone[0], e[1], 1e-5, 1e-5));
}

TEST(GcpcTest, HiddenStepsDoNotReachTheEncoder) {
  Gcpc m = MakeModel(true);
  torch::NoGradGuard no_grad;
  auto obs = torch::randn({2, 8, kObs});
  auto mask = LengthMask({8, 8}, 8);
  auto visible =
      GcpcImpl::SampleVisible(mask, 0.5, at::detail::createCPUGenerator(2));
  auto returns = torch::tensor({1.0f, 2.0f});
  auto slots = m->EncodeSlots(obs, visible, returns);
  auto changed =
      obs.clone().masked_fill(visible.logical_not().unsqueeze(-1), 42.0);
  EXPECT_TRUE(torch::allclose(slots, m->EncodeSlots(changed, visible, returns),
                              1e-5, 1e-5));
  // but the loss reads them: it is their reconstruction error
  EXPECT_GT(m->Loss(changed, mask, visible, returns).loss.item<double>(),
            m->Loss(obs, mask, visible, returns).loss.item<double>());
}

TEST(GcpcTest, GcpcReadsTheReturnAndGcpcNrDoesNot) {
  auto obs = torch::randn({2, 5, kObs});
  auto mask = LengthMask({5, 5}, 5);
  auto low = torch::tensor({10.0f, 10.0f});
  auto high = torch::tensor({900.0f, -300.0f});
  torch::NoGradGuard no_grad;
  Gcpc nr = MakeModel(false);
  EXPECT_TRUE(
      torch::equal(nr->Embed(obs, mask, low), nr->Embed(obs, mask, high)));
  EXPECT_TRUE(torch::equal(nr->GoalInput(high), torch::zeros({2, 1})));
  Gcpc g = MakeModel(true);
  EXPECT_GT((g->Embed(obs, mask, low) - g->Embed(obs, mask, high))
                .abs()
                .max()
                .item<double>(),
            1e-4);
  // standardised with the stored statistics
  EXPECT_NEAR(g->GoalInput(torch::tensor({200.0f}))[0][0].item<double>(), 2.0,
              1e-6);
}

// A toy set: per trajectory a sinusoid of its own frequency and phase in
// every dimension; the slots must carry both to reconstruct hidden steps.
TEST(GcpcTest, ReconstructionLossFallsOnAToySet) {
  torch::manual_seed(1);
  const int64_t b = 24, t = 16;
  auto freq = 0.2 + 0.6 * torch::rand({b, 1, 1});
  auto phase = 6.28 * torch::rand({b, 1, 1});
  auto steps = torch::arange(t, torch::kFloat32).view({1, t, 1});
  auto dimension = torch::arange(kObs, torch::kFloat32).view({1, 1, kObs});
  auto obs = torch::sin(freq * steps + phase + 0.5 * dimension);
  auto mask = LengthMask(std::vector<int64_t>(b, t), t);
  auto returns = torch::zeros({b});
  GcpcConfig c = TinyConfig(false);
  c.set_dropout(0.0);
  torch::manual_seed(2);
  Gcpc m(c, GcpcDims{kObs, 2});
  torch::optim::Adam opt(m->parameters(), torch::optim::AdamOptions(3e-3));
  auto eval_visible =
      GcpcImpl::SampleVisible(mask, 0.5, at::detail::createCPUGenerator(9));
  auto eval_loss = [&] {
    torch::NoGradGuard no_grad;
    m->eval();
    const double l =
        m->Loss(obs, mask, eval_visible, returns).loss.item<double>();
    m->train();
    return l;
  };
  const double before = eval_loss();
  for (int step = 0; step < 150; ++step) {
    auto loss =
        m->Loss(obs, mask, GcpcImpl::SampleVisible(mask, 0.5), returns).loss;
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  const double after = eval_loss();
  EXPECT_LT(after, 0.5 * before) << "before " << before << " after " << after;
}

TEST(GcpcTest, SaveLoadIdentity) {
  const std::string dir = ::testing::TempDir() + "/gcpc_save_load";
  fs::create_directories(dir);
  Gcpc m = MakeModel(true);
  m->SetReturnStats(123.0, 45.0);
  ASSERT_TRUE(SaveGcpc(m, dir + "/gcpc.pt").ok());
  auto loaded = LoadGcpc(dir + "/gcpc.pt", TinyConfig(true), GcpcDims{kObs, 2});
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_FALSE((*loaded)->is_training());
  EXPECT_DOUBLE_EQ((*loaded)->return_mean(), 123.0);
  EXPECT_DOUBLE_EQ((*loaded)->return_std(), 45.0);
  torch::NoGradGuard no_grad;
  auto obs = torch::randn({2, 7, kObs});
  auto mask = LengthMask({7, 2}, 7);
  auto returns = torch::tensor({3.0f, 300.0f});
  EXPECT_TRUE(torch::equal(m->Embed(obs, mask, returns),
                           (*loaded)->Embed(obs, mask, returns)));
  // a file of another architecture is refused, naming the path
  GcpcConfig other = TinyConfig(true);
  other.set_slot_dim(3);
  auto refused = LoadGcpc(dir + "/gcpc.pt", other, GcpcDims{kObs, 2});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("gcpc.pt"), std::string::npos);
}

// A dataset of 3 levels whose observations drift at a level-specific speed.
TrajectoryDataset ToyDataset() {
  TrajectoryDataset ds;
  ds.attrs.env_id = "Hopper-v4";
  ds.attrs.obs_dim = kObs;
  ds.attrs.act_dim = 2;
  ds.attrs.level_names = {"low", "medium", "expert"};
  torch::manual_seed(4);
  for (int i = 0; i < 30; ++i) {
    const int level = i % 3;
    const int len = 8 + (i % 5) * 3;
    std::vector<float> obs, next, act, rew;
    for (int t = 0; t < len; ++t) {
      for (int d = 0; d < kObs; ++d) {
        obs.push_back(std::sin(0.1f * (level + 1) * t + d) +
                      0.05f * torch::randn({1}).item<float>());
        next.push_back(obs.back());
      }
      act.push_back(std::tanh(0.3f * (level - 1)));
      act.push_back(0.2f);
      rew.push_back(1.0f + level);
    }
    EpisodeInfo meta;
    meta.length = len;
    meta.ret = std::nan("");
    meta.level = level;
    meta.split = i >= 24 ? 1 : 0;
    const absl::Status appended =
        ds.AppendEpisode(obs, next, act, rew, std::vector<uint8_t>(len, 0),
                         std::vector<uint8_t>(len, 0), meta);
    EXPECT_TRUE(appended.ok()) << appended;
  }
  return ds;
}

TEST(GcpcTrainingTest, TrainsResumesAndWritesARunFolder) {
  const TrajectoryDataset ds = ToyDataset();
  for (bool use_return : {true, false}) {
    const std::string out =
        ::testing::TempDir() + "/gcpc_run_" + (use_return ? "gcpc" : "nr");
    fs::remove_all(out);
    GcpcTrainingInputs in;
    in.dataset = &ds;
    in.config.set_env("Hopper-v4");
    in.config.mutable_preprocessing()->set_time_stride(2);
    in.config.mutable_preprocessing()->set_max_steps(10);
    in.config.mutable_preprocessing()->set_standardize_observations(true);
    *in.config.mutable_gcpc() = TinyConfig(use_return);
    GcpcRunOptions opt;
    opt.out_dir = out;
    opt.progress = false;
    opt.stop_after_epochs = 2;
    const absl::Status paused = TrainGcpc(in, opt);
    ASSERT_TRUE(paused.ok()) << paused;
    EXPECT_FALSE(FileExists(out + "/model.pbtxt"));  // paused
    // a second start without --resume is refused
    EXPECT_EQ(TrainGcpc(in, opt).code(), absl::StatusCode::kFailedPrecondition);
    opt.resume = true;
    opt.stop_after_epochs = -1;
    const absl::Status finished = TrainGcpc(in, opt);
    ASSERT_TRUE(finished.ok()) << finished;
    auto m = ReadTextProto<vte::v1::ModelManifest>(out + "/model.pbtxt");
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_EQ(m->encoder(), use_return ? vte::v1::ModelManifest::GCPC
                                       : vte::v1::ModelManifest::GCPC_NR);
    EXPECT_EQ(m->embedding_dim(), 8);
    EXPECT_EQ(m->embedding_stats().std_size(), 8);
    EXPECT_EQ(m->act_policy(), vte::v1::ModelManifest::BEHAVIOUR_CLONING);
    EXPECT_TRUE(m->files().contains("gcpc"));
    EXPECT_TRUE(m->files().contains("policy"));
    EXPECT_EQ(m->gcpc().use_return(), use_return);
    auto model = LoadGcpc(out + "/gcpc.pt", m->gcpc(), GcpcDims{kObs, 2});
    ASSERT_TRUE(model.ok()) << model.status();
    // the goal standardisation: the training returns' mean (24 episodes)
    EXPECT_GT((*model)->return_mean(), 10.0);
    EXPECT_TRUE(FileExists(out + "/embeddings.csv"));
    EXPECT_TRUE(FileExists(out + "/loss_curve.svg"));
    EXPECT_TRUE(FileExists(out + "/policy_curve.svg"));
    auto log = ReadFile(out + "/train.csv");
    ASSERT_TRUE(log.ok());
    EXPECT_EQ(std::count(log->begin(), log->end(), '\n'), 1 + 3);  // 3 epochs
  }
}

}  // namespace
}  // namespace vte
