// VTE: the transformer pieces, the posterior and its loss (shapes, KL at the
// prior, padding invariance), save/load, and the training stage on
// trajectories of two scripted Hopper policies (their embeddings separate,
// the run resumes bit-exactly, a LOVE extractor can feed it).
#include "vte/models/vte.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "absl/time/clock.h"
#include "tests/test_util/scripted_dataset.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/models/love.h"
#include "vte/models/vte_training.h"
#include "vte/nn/compute_threads.h"
#include "vte/nn/transformer.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::PipelineConfig;
using vte::v1::VteConfig;

VteConfig SmallConfig(VteConfig::Input input) {
  VteConfig c;
  c.set_input(input);
  c.set_feature_width(16);
  c.set_model_width(32);
  c.set_layers(2);
  c.set_heads(4);
  c.set_ffn_width(64);
  c.set_dropout(0.0);
  c.set_embedding_dim(4);
  c.set_decoder_hidden(32);
  c.set_decoder_layers(2);
  c.set_bc_alpha(0.5);
  c.set_kld_alpha(1.0);
  c.set_lr(3e-3);
  c.set_batch_trajectories(8);
  c.set_transitions_per_trajectory(16);
  c.set_epochs(4);
  c.set_stop_mu_change(0.0);  // never stops early unless a test says so
  c.set_patience(3);
  c.set_seed(5);
  return c;
}

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/vte_test_" + name + "_" +
                        std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(d, ec);
  return d;
}

// Two scripted Hopper policies, constant +0.5 or -0.5 torques with noise:
// level 0 = "plus", level 1 = "minus" (see tests/test_util/scripted_dataset.h).
TrajectoryDataset ScriptedHopperDataset(int per_policy, int held_out,
                                        int max_steps) {
  return vte::testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"},
                                             per_policy, held_out, max_steps);
}

VteDims DimsOf(const TrajectoryDataset& ds, int64_t num_skills = 0) {
  return {ds.attrs.obs_dim, ds.attrs.act_dim, num_skills};
}

PipelineConfig MlpPipeline(const VteConfig& vte) {
  PipelineConfig pc;
  pc.set_env("hopper");
  pc.mutable_preprocessing()->set_time_stride(2);
  pc.mutable_preprocessing()->set_max_steps(40);
  pc.mutable_preprocessing()->set_standardize_observations(true);
  *pc.mutable_vte() = vte;
  pc.set_torch_threads(1);
  return pc;
}

FeatureFn ObsActionFeatureFn() {
  return [](const TrajectoryBatch& b) -> absl::StatusOr<torch::Tensor> {
    return ObsActionFeatures(b);
  };
}

class VteTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetComputeThreads(1);
    torch::manual_seed(0);
  }
};

// ---------------------------------------------------------------------------
// transformer pieces

TEST_F(VteTest, TransformerIgnoresPaddedKeysButNotValidOnes) {
  TransformerEncoder enc(16, 2, 4, 32, 0.0, Activation::kGELU);
  enc->eval();
  torch::NoGradGuard no_grad;
  auto x = torch::randn({1, 6, 16});
  auto mask = torch::tensor({{true, true, true, true, false, false}});
  const auto y = enc->forward(x, mask);
  // junk at padded positions: valid outputs unchanged
  auto x2 = x.clone();
  x2.index_put_({0, torch::indexing::Slice(4, 6)}, 1e3 * torch::randn({2, 16}));
  const auto y2 = enc->forward(x2, mask);
  using torch::indexing::Slice;
  EXPECT_TRUE(torch::allclose(y.index({0, Slice(0, 4)}),
                              y2.index({0, Slice(0, 4)}), 1e-5, 1e-5));
  // the same sequence without the padding at all
  const auto y3 = enc->forward(x.index({Slice(), Slice(0, 4)}),
                               mask.index({Slice(), Slice(0, 4)}));
  EXPECT_TRUE(torch::allclose(y.index({0, Slice(0, 4)}), y3[0], 1e-5, 1e-5));
  // a valid step does influence the others (attention works at all)
  auto x4 = x.clone();
  x4.index_put_({0, 3}, torch::randn({16}));
  const auto y4 = enc->forward(x4, mask);
  EXPECT_GT((y.index({0, 0}) - y4.index({0, 0})).abs().max().item<float>(),
            1e-4);
}

TEST_F(VteTest, SinusoidalEncodingMatchesTheFormula) {
  const auto pe = SinusoidalPositionalEncoding(7, 6);
  ASSERT_EQ(pe.sizes(), (std::vector<int64_t>{7, 6}));
  for (int t : {0, 3, 6}) {
    for (int i = 0; i < 3; ++i) {
      const double angle = t / std::pow(10000.0, 2.0 * i / 6.0);
      EXPECT_NEAR(pe[t][2 * i].item<float>(), std::sin(angle), 1e-5);
      EXPECT_NEAR(pe[t][2 * i + 1].item<float>(), std::cos(angle), 1e-5);
    }
  }
  EXPECT_EQ(SinusoidalPositionalEncoding(3, 5).size(1), 5);  // odd width
}

// ---------------------------------------------------------------------------
// posterior and loss

TEST_F(VteTest, ValidatesItsConfigNamingTheField) {
  VteConfig c = SmallConfig(VteConfig::OBS_ACTION_MLP);
  EXPECT_TRUE(ValidateVteConfig(c).ok());
  c.set_heads(5);
  EXPECT_NE(std::string(ValidateVteConfig(c).message()).find("VteConfig.heads"),
            std::string::npos);
  c = SmallConfig(VteConfig::INPUT_UNSPECIFIED);
  EXPECT_NE(std::string(ValidateVteConfig(c).message()).find("VteConfig.input"),
            std::string::npos);
}

TEST_F(VteTest, PosteriorAndLossHaveTheRightShapes) {
  for (auto input : {VteConfig::SKILL_LOGITS, VteConfig::OBS_ACTION_MLP}) {
    SCOPED_TRACE(VteConfig::Input_Name(input));
    const VteDims dims{11, 3, 10};
    Vte model(SmallConfig(input), dims);
    const int64_t f = model->feature_dim();
    EXPECT_EQ(f, input == VteConfig::SKILL_LOGITS ? 12 : 14);
    auto features = torch::randn({3, 9, f});
    auto mask = torch::ones({3, 9}, torch::kBool);
    mask.index_put_({1, torch::indexing::Slice(5, 9)}, false);
    const VtePosterior q = model->forward(features, mask);
    for (const auto& t : {q.mu, q.logvar, q.z})
      EXPECT_EQ(t.sizes(), (std::vector<int64_t>{3, 4}));
    // Encode: the same posterior, z = mu, no noise drawn
    const VtePosterior m = model->Encode(features, mask);
    EXPECT_TRUE(torch::equal(m.mu, q.mu));
    EXPECT_TRUE(torch::equal(m.z, m.mu));
    EXPECT_FALSE(torch::equal(q.z, q.mu));
    const VteLossTerms l = model->Loss(features, mask, torch::randn({3, 5, 11}),
                                       torch::rand({3, 5, 3}) * 2 - 1);
    EXPECT_EQ(l.loss.dim(), 0);
    EXPECT_TRUE(std::isfinite(l.loss.item<double>()));
    EXPECT_NEAR(l.loss.item<double>(),
                0.5 * l.bc.item<double>() + 1.0 * l.kl.item<double>(), 1e-4);
    // the KL shared among a trajectory's steps, as in the ELBO
    VteConfig shared = SmallConfig(input);
    shared.set_kl_shared_steps(250);
    Vte same(shared, dims);
    torch::NoGradGuard no_grad;
    auto src = model->parameters(), dst = same->parameters();
    for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
    auto obs = torch::randn({3, 5, 11}), act = torch::rand({3, 5, 3}) * 2 - 1;
    const VteLossTerms full = model->Loss(features, mask, obs, act, false);
    const VteLossTerms part = same->Loss(features, mask, obs, act, false);
    EXPECT_NEAR(part.kl.item<double>(), full.kl.item<double>(), 1e-6);
    EXPECT_NEAR(part.loss.item<double>(),
                0.5 * full.bc.item<double>() + full.kl.item<double>() / 250,
                1e-4);
    const auto a = model->Act(torch::randn({2, 11}),
                              q.mu.index({torch::indexing::Slice(0, 2)}), true);
    EXPECT_EQ(a.sizes(), (std::vector<int64_t>{2, 3}));
  }
}

TEST_F(VteTest, KlIsZeroAtThePriorAndPositiveElsewhere) {
  const auto zero = torch::zeros({2, 10});
  EXPECT_EQ(VteImpl::KlToStandardNormal(zero, zero).abs().max().item<float>(),
            0.0f);
  // hand value: mu = 1 in every dimension, unit variance -> 0.5 per dimension
  EXPECT_NEAR(
      VteImpl::KlToStandardNormal(torch::ones({1, 10}), torch::zeros({1, 10}))
          .item<float>(),
      5.0, 1e-6);
  // logvar = log 2, mu = 0: 0.5 (2 - 1 - log 2) per dimension
  EXPECT_NEAR(VteImpl::KlToStandardNormal(torch::zeros({1, 1}),
                                          torch::full({1, 1}, std::log(2.0)))
                  .item<float>(),
              0.5 * (1.0 - std::log(2.0)), 1e-6);
}

TEST_F(VteTest, PaddingChangesNoPosteriorAndNoLoss) {
  for (auto input : {VteConfig::SKILL_LOGITS, VteConfig::OBS_ACTION_MLP}) {
    SCOPED_TRACE(VteConfig::Input_Name(input));
    VteConfig config = SmallConfig(input);
    config.set_dropout(0.1);  // eval mode must switch it off
    Vte model(config, VteDims{11, 3, 10});
    model->eval();
    torch::NoGradGuard no_grad;
    using torch::indexing::Slice;
    const int64_t f = model->feature_dim();
    const auto a = torch::randn({1, 6, f});
    const auto b = torch::randn({1, 15, f});
    const auto q_alone = model->forward(a, torch::ones({1, 6}, torch::kBool));
    // appended padding holding junk
    auto padded = torch::cat({a, 50 * torch::randn({1, 9, f})}, 1);
    auto pmask = torch::zeros({1, 15}, torch::kBool);
    pmask.index_put_({0, Slice(0, 6)}, true);
    const auto q_padded = model->forward(padded, pmask);
    EXPECT_TRUE(torch::allclose(q_alone.mu, q_padded.mu, 1e-5, 1e-5));
    EXPECT_TRUE(torch::allclose(q_alone.logvar, q_padded.logvar, 1e-5, 1e-5));
    // batched next to a longer trajectory
    const auto q_batch =
        model->forward(torch::cat({padded, b}),
                       torch::cat({pmask, torch::ones({1, 15}, torch::kBool)}));
    EXPECT_TRUE(torch::allclose(q_alone.mu, q_batch.mu.index({Slice(0, 1)}),
                                1e-5, 1e-5));
    EXPECT_TRUE(torch::allclose(
        q_alone.logvar, q_batch.logvar.index({Slice(0, 1)}), 1e-5, 1e-5));
    // the loss, sampled with the same noise, ignores the padding too
    const auto obs = torch::randn({1, 8, 11});
    const auto act = torch::rand({1, 8, 3}) * 2 - 1;
    torch::manual_seed(3);
    const auto l_alone =
        model->Loss(a, torch::ones({1, 6}, torch::kBool), obs, act, true);
    torch::manual_seed(3);
    const auto l_padded = model->Loss(padded, pmask, obs, act, true);
    EXPECT_NEAR(l_alone.loss.item<double>(), l_padded.loss.item<double>(),
                1e-5);
    EXPECT_NEAR(l_alone.kl.item<double>(), l_padded.kl.item<double>(), 1e-6);
    // and in a batch it is the mean of the per-trajectory losses (e = mu)
    const auto obs_b = torch::randn({1, 8, 11});
    const auto act_b = torch::rand({1, 8, 3}) * 2 - 1;
    const auto l_a =
        model->Loss(a, torch::ones({1, 6}, torch::kBool), obs, act, false);
    const auto l_b =
        model->Loss(b, torch::ones({1, 15}, torch::kBool), obs_b, act_b, false);
    const auto l_ab =
        model->Loss(torch::cat({padded, b}),
                    torch::cat({pmask, torch::ones({1, 15}, torch::kBool)}),
                    torch::cat({obs, obs_b}), torch::cat({act, act_b}), false);
    EXPECT_NEAR(l_ab.loss.item<double>(),
                0.5 * (l_a.loss.item<double>() + l_b.loss.item<double>()),
                1e-4);
  }
}

TEST_F(VteTest, SkillPoolingIsTheMeanOverValidSteps) {
  auto logits = torch::tensor({{{1.0f, 2.0f}, {3.0f, 6.0f}, {100.0f, 100.0f}}});
  auto mask = torch::tensor({{true, true, false}});
  const auto e = SkillPoolingEmbedding(logits, mask);
  EXPECT_FLOAT_EQ(e[0][0].item<float>(), 2.0f);
  EXPECT_FLOAT_EQ(e[0][1].item<float>(), 4.0f);
  EXPECT_EQ(SkillLogitFeatures(logits, torch::zeros({1, 3, 2})).size(2), 4);
}

TEST_F(VteTest, SaveLoadAndRerunGiveIdenticalOutputs) {
  const std::string dir = FreshDir("saveload");
  ASSERT_TRUE(MakeDirectories(dir).ok());
  const VteConfig config = SmallConfig(VteConfig::SKILL_LOGITS);
  const VteDims dims{11, 3, 10};
  Vte model(config, dims);
  model->eval();
  const auto features = torch::randn({2, 7, model->feature_dim()});
  const auto mask = torch::ones({2, 7}, torch::kBool);
  const auto obs = torch::randn({2, 11});
  ASSERT_TRUE(SaveVte(model, dir + "/vte.pt").ok());
  auto loaded = LoadVte(dir + "/vte.pt", config, dims);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  torch::NoGradGuard no_grad;
  torch::manual_seed(9);
  const auto q1 = model->forward(features, mask);
  torch::manual_seed(9);
  const auto q2 = (*loaded)->forward(features, mask);
  EXPECT_TRUE(torch::equal(q1.mu, q2.mu));
  EXPECT_TRUE(torch::equal(q1.logvar, q2.logvar));
  EXPECT_TRUE(torch::equal(q1.z, q2.z));
  EXPECT_TRUE(torch::equal(model->Act(obs, q1.mu, true),
                           (*loaded)->Act(obs, q2.mu, true)));
  // a file of another architecture is refused, naming the path
  VteConfig wider = config;
  wider.set_model_width(64);
  auto bad = LoadVte(dir + "/vte.pt", wider, dims);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(std::string(bad.status().message()).find("vte.pt"),
            std::string::npos);
  EXPECT_EQ(LoadVte(dir + "/missing.pt", config, dims).status().code(),
            absl::StatusCode::kNotFound);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------
// training

// Nearest-centroid accuracy of 2-group embeddings, the centroid distance
// relative to the mean within-group standard deviation, and that distance.
std::tuple<double, double, double> Separation(const EmbeddingTable& t,
                                              int split) {
  std::vector<int64_t> g0, g1;
  for (size_t i = 0; i < t.episodes.size(); ++i) {
    if (t.splits[i] != split) continue;
    (t.levels[i] == 0 ? g0 : g1).push_back(static_cast<int64_t>(i));
  }
  const auto e0 = t.e.index_select(0, torch::tensor(g0)),
             e1 = t.e.index_select(0, torch::tensor(g1));
  const auto c0 = e0.mean(0), c1 = e1.mean(0);
  const double within =
      0.5 * (e0.std(0).mean().item<double>() + e1.std(0).mean().item<double>());
  const double between = (c0 - c1).norm().item<double>();
  int correct = 0;
  for (int64_t i = 0; i < e0.size(0); ++i)
    correct +=
        (e0[i] - c0).norm().item<double>() < (e0[i] - c1).norm().item<double>();
  for (int64_t i = 0; i < e1.size(0); ++i)
    correct +=
        (e1[i] - c1).norm().item<double>() < (e1[i] - c0).norm().item<double>();
  return {static_cast<double>(correct) / (e0.size(0) + e1.size(0)),
          between / std::max(1e-9, within), between};
}

TEST_F(VteTest, EmbeddingsOfTwoScriptedPoliciesSeparateAndCondition) {
  const TrajectoryDataset ds = ScriptedHopperDataset(
      /*per_policy=*/24, /*held_out=*/4, /*max_steps=*/80);
  VteConfig config = SmallConfig(VteConfig::OBS_ACTION_MLP);
  config.set_epochs(60);
  // a weak prior: the state alone predicts much of these policies' actions,
  // and at kld_alpha 1 the posterior collapses to the prior on this toy
  config.set_kld_alpha(0.02);
  const std::string dir = FreshDir("separate");
  VteTrainingInputs in;
  in.dataset = &ds;
  in.config = MlpPipeline(config);
  in.dims = DimsOf(ds);
  in.features = ObsActionFeatureFn();
  VteRunOptions opt;
  opt.out_dir = dir;
  opt.progress = false;
  const absl::Time t0 = absl::Now();
  ASSERT_TRUE(TrainVte(in, opt).ok());
  std::fprintf(stderr, "60 epochs of %d trajectories: %.1f s\n",
               ds.num_episodes(), absl::ToDoubleSeconds(absl::Now() - t0));

  auto table = ReadEmbeddingTable(dir + "/embeddings.csv");
  ASSERT_TRUE(table.ok()) << table.status();
  ASSERT_EQ(table->e.size(0), ds.num_episodes());
  ASSERT_EQ(table->e.size(1), 4);
  auto log = CsvWriter::Read(dir + "/train.csv");
  ASSERT_TRUE(log.ok());
  const double posterior_std = log->rows.back()[log->Column("posterior_std")];
  for (int split : {0, 1}) {
    const auto [accuracy, ratio, distance] = Separation(*table, split);
    SCOPED_TRACE(split);
    std::fprintf(stderr,
                 "split %d: accuracy %.2f, centroid distance %.3f = %.1f "
                 "within-std, %.1f posterior std\n",
                 split, accuracy, distance, ratio, distance / posterior_std);
    EXPECT_EQ(accuracy, 1.0);
    EXPECT_GT(ratio, 3.0);
    EXPECT_GT(distance, 2.0 * posterior_std);  // not a collapsed posterior
  }
  // the decoder conditioned on each policy's mean embedding acts like it
  auto run = LoadVteRun(dir);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_EQ(run->manifest.encoder(), vte::v1::ModelManifest::VTE_MLP);
  ASSERT_EQ(run->manifest.embedding_stats().mean_size(), 4);
  ASSERT_EQ(run->manifest.observation_stats().mean_size(), ds.attrs.obs_dim);
  std::vector<int64_t> plus, minus;
  for (size_t i = 0; i < table->episodes.size(); ++i)
    (table->levels[i] == 0 ? plus : minus).push_back(i);
  torch::NoGradGuard no_grad;
  const auto obs =
      torch::zeros({1, ds.attrs.obs_dim});  // the standardised mean state
  const auto a_plus = run->model->Act(
      obs, table->e.index_select(0, torch::tensor(plus)).mean(0, true), true);
  const auto a_minus = run->model->Act(
      obs, table->e.index_select(0, torch::tensor(minus)).mean(0, true), true);
  std::fprintf(stderr, "decoder means: plus %.3f minus %.3f\n",
               a_plus.mean().item<float>(), a_minus.mean().item<float>());
  EXPECT_GT(a_plus.mean().item<float>(), 0.2);
  EXPECT_LT(a_minus.mean().item<float>(), -0.2);
  // the embedding statistics are those of the training episodes' means
  std::vector<int64_t> train;
  for (size_t i = 0; i < table->episodes.size(); ++i) {
    if (table->splits[i] == 0) train.push_back(i);
  }
  const auto tm = table->e.index_select(0, torch::tensor(train));
  EXPECT_NEAR(run->manifest.embedding_stats().mean(0),
              tm.mean(0)[0].item<float>(), 1e-4);
  EXPECT_NEAR(run->manifest.embedding_stats().std(0),
              tm.std(0, false)[0].item<float>(), 1e-4);
  // logs
  EXPECT_EQ(log->rows.size(), 60u);
  EXPECT_LT(log->rows.back()[log->Column("bc")],
            log->rows.front()[log->Column("bc")]);
  EXPECT_TRUE(FileExists(dir + "/loss_curve.svg"));
  fs::remove_all(dir);
}

TEST_F(VteTest, ResumesBitExactlyAndStopsEarlyWhenMuStopsMoving) {
  const TrajectoryDataset ds = ScriptedHopperDataset(10, 2, 40);
  VteConfig config = SmallConfig(VteConfig::OBS_ACTION_MLP);
  config.set_epochs(4);
  config.set_dropout(0.1);  // dropout noise must be restored too
  VteTrainingInputs in;
  in.dataset = &ds;
  in.config = MlpPipeline(config);
  in.dims = DimsOf(ds);
  in.features = ObsActionFeatureFn();
  VteRunOptions opt;
  opt.progress = false;
  // straight through
  opt.out_dir = FreshDir("straight");
  ASSERT_TRUE(TrainVte(in, opt).ok());
  // stopped after 2 epochs, refused without --resume, resumed
  VteRunOptions part = opt;
  part.out_dir = FreshDir("resumed");
  part.stop_after_epochs = 2;
  ASSERT_TRUE(TrainVte(in, part).ok());
  EXPECT_FALSE(FileExists(part.out_dir + "/vte.pt"));
  EXPECT_EQ(TrainVte(in, part).code(), absl::StatusCode::kFailedPrecondition);
  part.stop_after_epochs = -1;
  part.resume = true;
  ASSERT_TRUE(TrainVte(in, part).ok());
  auto a = ReadFile(opt.out_dir + "/vte.pt"),
       b = ReadFile(part.out_dir + "/vte.pt");
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(*a == *b) << "resumed weights differ";
  EXPECT_EQ(*ReadFile(opt.out_dir + "/embeddings.csv"),
            *ReadFile(part.out_dir + "/embeddings.csv"));
  auto la = CsvWriter::Read(opt.out_dir + "/train.csv"),
       lb = CsvWriter::Read(part.out_dir + "/train.csv");
  ASSERT_EQ(la->rows.size(), lb->rows.size());
  EXPECT_EQ(la->rows.back()[la->Column("loss")],
            lb->rows.back()[lb->Column("loss")]);

  // a huge stop_mu_change: calm from the second epoch on, stop after patience
  VteRunOptions early = opt;
  early.out_dir = FreshDir("early");
  VteTrainingInputs in_early = in;
  in_early.config.mutable_vte()->set_epochs(50);
  in_early.config.mutable_vte()->set_stop_mu_change(1e9);
  in_early.config.mutable_vte()->set_patience(2);
  ASSERT_TRUE(TrainVte(in_early, early).ok());
  auto le = CsvWriter::Read(early.out_dir + "/train.csv");
  ASSERT_TRUE(le.ok());
  EXPECT_EQ(le->rows.size(),
            3u);  // epoch 1 has no change yet, epochs 2 and 3 are calm
  EXPECT_TRUE(FileExists(early.out_dir + "/vte.pt"));
  for (const auto& d : {opt.out_dir, part.out_dir, early.out_dir})
    fs::remove_all(d);
}

TEST_F(VteTest, TrainsOnTheSkillLogitsOfALoveExtractor) {
  const TrajectoryDataset ds = ScriptedHopperDataset(6, 1, 30);
  vte::v1::LoveConfig lc;
  lc.set_hidden(16);
  lc.set_num_skills(5);
  lc.set_state_size(4);
  lc.set_boundary_conv_layers(2);
  lc.set_boundary_kernel(3);
  lc.set_max_segments(10);
  lc.set_max_segment_length(100);
  lc.set_min_segment_length(2);
  lc.set_temperature_start(1.0);
  lc.set_temperature_end(0.1);
  lc.set_temperature_anneal_steps(10);
  lc.set_skill_temperature(0.1);
  lc.set_lr(5e-4);
  lc.set_grad_clip(10);
  lc.set_batch_size(4);
  lc.set_epochs(1);
  lc.set_eval_every(10);
  lc.set_infocost_max(1);
  lc.set_elbo_budget(1);
  torch::manual_seed(1);
  auto love = MakeLove(ds.attrs.obs_dim, ds.attrs.act_dim, lc);
  ASSERT_TRUE(love.ok()) << love.status();
  Love extractor = *love;
  VteConfig config = SmallConfig(VteConfig::SKILL_LOGITS);
  config.set_epochs(2);
  VteTrainingInputs in;
  in.dataset = &ds;
  in.config = MlpPipeline(config);
  *in.config.mutable_love() = lc;
  in.dims = DimsOf(ds, lc.num_skills());
  in.features =
      [extractor](
          const TrajectoryBatch& b) mutable -> absl::StatusOr<torch::Tensor> {
    const SkillLogits s = extractor->Extract(b);
    return SkillLogitFeatures(s.skill_logits, s.boundary_logits);
  };
  in.love_path = "love.pt";
  VteRunOptions opt;
  opt.out_dir = FreshDir("love");
  opt.progress = false;
  const absl::Status s = TrainVte(in, opt);
  ASSERT_TRUE(s.ok()) << s;
  auto run = LoadVteRun(opt.out_dir);
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_EQ(run->manifest.encoder(), vte::v1::ModelManifest::VTE);
  EXPECT_EQ(run->manifest.love().num_skills(), 5);
  EXPECT_EQ(run->manifest.files().at("love").path(), "love.pt");
  auto pooled = ReadEmbeddingTable(opt.out_dir + "/skill_pooling.csv");
  ASSERT_TRUE(pooled.ok()) << pooled.status();
  EXPECT_EQ(pooled->e.size(1), 5);
  EXPECT_EQ(pooled->e.size(0), ds.num_episodes());
  // skill logits are negative squared distances: their mean is <= 0
  EXPECT_LE(pooled->e.max().item<float>(), 0.0f);
  // the wrong feature width is refused with a message
  VteTrainingInputs wrong = in;
  wrong.dims.num_skills = 7;
  VteRunOptions wopt = opt;
  wopt.out_dir = FreshDir("love_wrong");
  const absl::Status w = TrainVte(wrong, wopt);
  EXPECT_EQ(w.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(std::string(w.message()).find("columns"), std::string::npos);
  fs::remove_all(opt.out_dir);
  fs::remove_all(wopt.out_dir);
}

}  // namespace
}  // namespace vte
