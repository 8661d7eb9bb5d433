// The LOVE skill extractor and its training stage on a toy dataset of two
// separable behaviours: shapes, forced reads, padding invariance, the loss
// falling, save/load, clustering-based early stopping, resume after a stop.
#include "vte/models/love.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/bundle/bundle_fixture.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/models/love_training.h"
#include "vte/nn/compute_threads.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/spare_cores.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
constexpr int kObs = 4, kAct = 2;

// Behaviour 0 ("wave") steers along a rotating direction that the
// observation shows; behaviour 1 ("hold") pushes a constant action. Lengths
// vary from 12 to 30 steps. The first `heldout_per_level` episodes of each
// behaviour are held-out demonstrations (split 1); with `scramble_labels`
// their level labels no longer follow the behaviour.
TrajectoryDataset ToyDataset(int per_level, int heldout_per_level,
                             uint64_t seed, bool scramble_labels = false) {
  TrajectoryDataset ds;
  ds.attrs.env_id = "Hopper-v4";
  ds.attrs.obs_dim = kObs;
  ds.attrs.act_dim = kAct;
  ds.attrs.level_names = {"wave", "hold"};
  Rng rng(seed);
  for (int i = 0; i < per_level; ++i) {
    for (int level = 0; level < 2; ++level) {
      const int len = 12 + static_cast<int>(rng.UniformInt(19));
      const double phase = rng.Uniform(0, 6.28);
      std::vector<float> obs, next, act, rew(len, 0.0f);
      std::vector<uint8_t> term(len, 0), timeout(len, 0);
      timeout[len - 1] = 1;
      for (int t = 0; t <= len; ++t) {
        const double a = 0.5 * t + phase;
        std::vector<float> o =
            level == 0 ? std::vector<float>{static_cast<float>(std::cos(a)),
                                            static_cast<float>(std::sin(a)),
                                            0.1f, 0.0f}
                       : std::vector<float>{0.2f, -0.1f, 1.0f,
                                            static_cast<float>(t) / len};
        for (float& v : o) v += static_cast<float>(0.05 * rng.Normal());
        if (t < len) obs.insert(obs.end(), o.begin(), o.end());
        if (t > 0) next.insert(next.end(), o.begin(), o.end());
        if (t == len) break;
        if (level == 0) {
          act.push_back(static_cast<float>(0.8 * std::sin(a)));
          act.push_back(static_cast<float>(-0.8 * std::cos(a)));
        } else {
          act.push_back(static_cast<float>(0.7 + 0.05 * rng.Normal()));
          act.push_back(static_cast<float>(-0.6 + 0.05 * rng.Normal()));
        }
      }
      EpisodeInfo meta;
      meta.length = len;
      meta.ret = std::numeric_limits<double>::quiet_NaN();
      meta.split = i < heldout_per_level ? 1 : 0;
      meta.level = scramble_labels && meta.split == 1 ? i % 2 : level;
      meta.seed = 100 * i + level;
      meta.policy = level == 0 ? "wave" : "hold";
      const absl::Status s =
          ds.AppendEpisode(obs, next, act, rew, term, timeout, meta);
      EXPECT_TRUE(s.ok()) << s;
    }
  }
  return ds;
}

// The bundle fixture's tiny LOVE, wider, with a held-out split for the
// clustering early stop.
vte::v1::LoveConfig SmallConfig() {
  vte::v1::LoveConfig c = vte::testing::TinyLoveConfig({});
  c.set_hidden(32);
  c.set_heldout_fraction(0.2);
  return c;
}

vte::v1::PipelineConfig SmallPipeline() {
  vte::v1::PipelineConfig p;
  p.set_env("hopper");
  p.mutable_preprocessing()->set_time_stride(1);
  p.mutable_preprocessing()->set_max_steps(0);
  p.mutable_preprocessing()->set_standardize_observations(true);
  *p.mutable_love() = SmallConfig();
  p.set_torch_threads(1);
  return p;
}

std::vector<TrajectoryView> Views(const TrajectoryDataset& ds,
                                  const std::vector<int>& eps) {
  std::vector<TrajectoryView> v;
  for (int e : eps) {
    v.push_back({ds.EpisodeObservations(e), ds.EpisodeActions(e),
                 ds.episodes[e].length});
  }
  return v;
}

TrajectoryBatch Pack(const TrajectoryDataset& ds, const std::vector<int>& eps) {
  vte::v1::SequencePreprocessing pre;
  pre.set_time_stride(1);
  return PackTrajectories(Views(ds, eps), kObs, kAct, pre);
}

// The same rows with `extra` more padding steps.
TrajectoryBatch AddPadding(const TrajectoryBatch& b, int64_t extra) {
  namespace F = torch::nn::functional;
  TrajectoryBatch p = b;
  p.obs = F::pad(b.obs, F::PadFuncOptions({0, 0, 0, extra}));
  p.act = F::pad(b.act, F::PadFuncOptions({0, 0, 0, extra}));
  p.mask = F::pad(b.mask.to(torch::kFloat), F::PadFuncOptions({0, extra}))
               .to(torch::kBool);
  return p;
}

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/love_test_" + name;
  fs::remove_all(d);
  return d;
}

class LoveTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { SetComputeThreads(1); }
  void SetUp() override {
    torch::manual_seed(1);
    data_ = ToyDataset(16, 0, 42);
    love_ = Love(kObs, kAct, SmallConfig());
  }
  TrajectoryDataset data_;
  Love love_{nullptr};
};

TEST_F(LoveTest, ValidatesItsConfig) {
  EXPECT_TRUE(ValidateLoveConfig(SmallConfig()).ok());
  auto c = SmallConfig();
  c.set_num_skills(1);
  EXPECT_NE(ValidateLoveConfig(c).message().find("num_skills"),
            std::string::npos);
  c = SmallConfig();
  c.set_skill_temperature(0);
  EXPECT_NE(ValidateLoveConfig(c).message().find("skill_temperature"),
            std::string::npos);
  EXPECT_FALSE(MakeLove(0, kAct, SmallConfig()).ok());
}

TEST_F(LoveTest, OutputsHaveTheRightShapesAndAreZeroOnPadding) {
  const TrajectoryBatch b = Pack(data_, {0, 1, 2});
  const SkillLogits out = love_->Extract(b);
  const int64_t steps = b.steps();
  EXPECT_EQ(out.skill_logits.sizes(), (std::vector<int64_t>{3, steps, 4}));
  EXPECT_EQ(out.boundary_logits.sizes(), (std::vector<int64_t>{3, steps, 2}));
  auto pad = (~b.mask).unsqueeze(-1);
  EXPECT_EQ((out.skill_logits * pad).abs().sum().item<float>(), 0.0f);
  EXPECT_EQ((out.boundary_logits * pad).abs().sum().item<float>(), 0.0f);
  // skill logits are negative squared distances
  EXPECT_LE((out.skill_logits * b.mask.unsqueeze(-1)).max().item<float>(),
            0.0f);
  EXPECT_FALSE(out.skill_logits.requires_grad());

  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(3);
  love_->train();
  const LoveForward f = love_->Forward(b, 1.0, gen);
  EXPECT_EQ(f.boundaries.sizes(), (std::vector<int64_t>{3, steps, 2}));
  EXPECT_EQ(f.action_recon.sizes(), (std::vector<int64_t>{3, steps, kAct}));
  EXPECT_EQ(f.skills.sizes(), (std::vector<int64_t>{3, steps}));
  EXPECT_GE(f.skills.min().item<int64_t>(), 0);
  EXPECT_LT(f.skills.max().item<int64_t>(), 4);
}

TEST_F(LoveTest, ReadsAreForcedAtTheFirstAndLastValidStepAndSpacedOtherwise) {
  const TrajectoryBatch b = Pack(data_, {0, 1, 2, 3, 4, 5});
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(4);
  for (bool training : {true, false}) {
    love_->train(training);
    for (int rep = 0; rep < 5; ++rep) {
      const LoveForward f = love_->Forward(b, 1.0, gen);
      int interior_reads = 0;
      for (int64_t r = 0; r < b.batch(); ++r) {
        const int64_t len = b.lengths[r].item<int64_t>();
        auto read = f.boundaries[r].select(-1, 0);
        auto copy = f.boundaries[r].select(-1, 1);
        EXPECT_EQ(read[0].item<float>(), 1.0f);
        EXPECT_EQ(read[len - 1].item<float>(), 1.0f);
        EXPECT_EQ((read + copy).narrow(0, 0, len).min().item<float>(), 1.0f);
        EXPECT_EQ((read + copy)
                      .narrow(0, len, b.steps() - len)
                      .abs()
                      .sum()
                      .item<float>(),
                  0.0f);
        int64_t prev = 0;
        for (int64_t t = 1; t < len - 1; ++t) {
          if (read[t].item<float>() != 1.0f) continue;
          EXPECT_GE(t - prev, 3) << "row " << r << " step " << t;
          prev = t;
          ++interior_reads;
        }
      }
      if (training) {
        EXPECT_GT(interior_reads, 0) << "untrained Gumbel samples should read";
      }
    }
  }
  // Extract reports the forced reads as saturated read logits
  const SkillLogits out = love_->Extract(b);
  for (int64_t r = 0; r < b.batch(); ++r) {
    const int64_t len = b.lengths[r].item<int64_t>();
    for (int64_t t : {int64_t{0}, len - 1}) {
      EXPECT_GT(out.boundary_logits[r][t][0].item<float>(), 6.0f);
      EXPECT_LT(out.boundary_logits[r][t][1].item<float>(), -6.0f);
    }
  }
}

TEST_F(LoveTest, PaddingChangesNoOutputAndNoLoss) {
  // trajectory 0 alone, and next to the longest trajectory
  int longest = 0;
  for (int e = 0; e < data_.num_episodes(); ++e) {
    if (data_.episodes[e].length > data_.episodes[longest].length) longest = e;
  }
  ASSERT_LT(data_.episodes[0].length, data_.episodes[longest].length);
  // some training first, so BatchNorm statistics are not the identity
  at::Generator warm = at::make_generator<at::CPUGeneratorImpl>(8);
  torch::optim::Adam opt(love_->parameters(), torch::optim::AdamOptions(1e-3));
  love_->train();
  for (int i = 0; i < 5; ++i) {
    opt.zero_grad();
    love_->Loss(Pack(data_, {2, 3, 4, 5}), 1.0, 0.01, warm).total.backward();
    opt.step();
  }

  const TrajectoryBatch alone = Pack(data_, {0});
  const TrajectoryBatch pair = Pack(data_, {0, longest});
  const int64_t len = alone.steps();
  const SkillLogits a = love_->Extract(alone), p = love_->Extract(pair);
  EXPECT_TRUE(torch::allclose(a.skill_logits[0],
                              p.skill_logits[0].narrow(0, 0, len), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(a.boundary_logits[0],
                              p.boundary_logits[0].narrow(0, 0, len), 1e-5,
                              1e-5));

  // the loss of one trajectory with and without extra padding, in both modes
  const TrajectoryBatch padded = AddPadding(alone, 17);
  for (bool training : {false, true}) {
    love_->train(training);
    at::Generator g1 = at::make_generator<at::CPUGeneratorImpl>(9);
    at::Generator g2 = at::make_generator<at::CPUGeneratorImpl>(9);
    const LoveLoss l1 = love_->Loss(alone, 0.5, 0.02, g1);
    const LoveLoss l2 = love_->Loss(padded, 0.5, 0.02, g2);
    SCOPED_TRACE(training ? "training" : "eval");
    EXPECT_NEAR(l1.total.item<double>(), l2.total.item<double>(), 1e-5);
    EXPECT_NEAR(l1.recon, l2.recon, 1e-6);
    EXPECT_NEAR(l1.kl_m, l2.kl_m, 1e-5);
    EXPECT_NEAR(l1.kl_s, l2.kl_s, 1e-5);
    EXPECT_NEAR(l1.kl_z, l2.kl_z, 1e-5);
    EXPECT_NEAR(l1.infocost, l2.infocost, 1e-5);
    EXPECT_NEAR(l1.vq, l2.vq, 1e-6);
    EXPECT_DOUBLE_EQ(l1.segments, l2.segments);
  }
}

TEST_F(LoveTest, TheInfoCostCoefficientWeightsTheInfoCost) {
  love_->eval();
  const TrajectoryBatch b = Pack(data_, {0, 1, 2, 3});
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  const LoveLoss l0 = love_->Loss(b, 1.0, 0.0, gen);
  const LoveLoss l1 = love_->Loss(b, 1.0, 2.0, gen);
  EXPECT_GT(l0.infocost, 0.0);
  EXPECT_NEAR(l1.total.item<double>() - l0.total.item<double>(),
              2.0 * l0.infocost, 1e-4);
  EXPECT_NEAR(l0.neg_elbo, l0.recon + l0.kl_z + l0.kl_s + l0.kl_m, 1e-9);
}

TEST_F(LoveTest, LossFallsOnTwoSeparableBehaviours) {
  torch::optim::Adam opt(love_->parameters(),
                         torch::optim::AdamOptions(3e-3).amsgrad(true));
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(2);
  love_->train();
  Rng rng(1);
  std::vector<double> recon, total;
  for (int step = 0; step < 120; ++step) {
    std::vector<int> eps;
    for (int i = 0; i < 8; ++i)
      eps.push_back(static_cast<int>(rng.UniformInt(data_.num_episodes())));
    const double temp = std::max(0.1, std::pow(0.98, step));
    LoveLoss l = love_->Loss(Pack(data_, eps), temp, 0.001, gen);
    opt.zero_grad();
    l.total.backward();
    torch::nn::utils::clip_grad_norm_(love_->parameters(), 10.0);
    opt.step();
    recon.push_back(l.recon);
    total.push_back(l.total.item<double>());
  }
  auto mean = [](const std::vector<double>& v, size_t from, size_t to) {
    double s = 0;
    for (size_t i = from; i < to; ++i) s += v[i];
    return s / (to - from);
  };
  EXPECT_LT(mean(recon, 110, 120), 0.4 * mean(recon, 0, 10));
  EXPECT_LT(mean(total, 110, 120), 0.6 * mean(total, 0, 10));
}

// Extract's boundary and skill branches on two threads when a core is
// spare (as a lone serving call) give exactly the one-thread outputs.
TEST_F(LoveTest, ExtractIsTheSameWithACoreToSpare) {
  love_->eval();
  const TrajectoryBatch b = Pack(data_, {0, 1, 2, 3});
  const SkillLogits one = love_->Extract(b);
  SpareCores::Enable(2);
  SkillLogits two;
  {
    SpareCores::Busy worker;
    two = love_->Extract(b);
  }
  SpareCores::Enable(0);
  EXPECT_TRUE(torch::equal(one.skill_logits, two.skill_logits));
  EXPECT_TRUE(torch::equal(one.boundary_logits, two.boundary_logits));
}

TEST_F(LoveTest, SaveLoadAndRerunGiveIdenticalOutputs) {
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(6);
  torch::optim::Adam opt(love_->parameters(), torch::optim::AdamOptions(1e-3));
  love_->train();
  for (int i = 0; i < 5; ++i) {
    opt.zero_grad();
    love_->Loss(Pack(data_, {0, 1, 2, 3}), 1.0, 0.0, gen).total.backward();
    opt.step();
  }
  const std::string dir = FreshDir("save");
  ASSERT_TRUE(MakeDirectories(dir).ok());
  ASSERT_TRUE(SaveLove(love_, dir + "/love.pt").ok());
  auto loaded = LoadLove(dir + "/love.pt", kObs, kAct, SmallConfig());
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_FALSE((*loaded)->is_training());

  const TrajectoryBatch b = Pack(data_, {4, 5, 6});
  const SkillLogits before = love_->Extract(b), after = (*loaded)->Extract(b);
  EXPECT_TRUE(torch::equal(before.skill_logits, after.skill_logits));
  EXPECT_TRUE(torch::equal(before.boundary_logits, after.boundary_logits));
  const SkillLogits again = (*loaded)->Extract(b);
  EXPECT_TRUE(torch::equal(after.skill_logits, again.skill_logits));

  // the eval-mode objective matches too
  love_->eval();
  at::Generator g1 = at::make_generator<at::CPUGeneratorImpl>(1);
  at::Generator g2 = at::make_generator<at::CPUGeneratorImpl>(1);
  EXPECT_EQ(love_->Loss(b, 0.5, 0.01, g1).total.item<double>(),
            (*loaded)->Loss(b, 0.5, 0.01, g2).total.item<double>());

  auto other = SmallConfig();
  other.set_hidden(16);
  auto wrong = LoadLove(dir + "/love.pt", kObs, kAct, other);
  EXPECT_EQ(wrong.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(wrong.status().message().find("shape"), std::string::npos)
      << wrong.status();
  EXPECT_FALSE(LoadLove(dir + "/missing.pt", kObs, kAct, SmallConfig()).ok());
}

TEST(LoveTrainingTest, ShippedPipelineConfigsAreValid) {
  const char* root = VTE_SOURCE_DIR;
  if (root == nullptr) GTEST_SKIP() << "VTE_SOURCE_DIR is not set";
  for (const char* env : {"hopper", "walker2d", "halfcheetah"}) {
    const std::string path =
        absl::StrCat(root, "/configs/pipeline_", env, ".pbtxt");
    auto c = ReadTextProto<vte::v1::PipelineConfig>(path);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_TRUE(ValidateLoveStage(*c).ok())
        << path << ": " << ValidateLoveStage(*c);
    EXPECT_EQ(c->torch_threads(), 1) << path;
  }
}

TEST(LoveTrainingTest, SplitsOnHeldOutDemonstrationsOrASeededFraction) {
  const TrajectoryDataset with_demos = ToyDataset(10, 3, 1);
  const LoveSplit s = SplitEpisodes(with_demos, SmallConfig());
  EXPECT_EQ(s.heldout.size(), 6u);
  EXPECT_EQ(s.train.size(), 14u);
  for (int e : s.heldout) EXPECT_EQ(with_demos.episodes[e].split, 1);

  const TrajectoryDataset no_demos = ToyDataset(10, 0, 1);
  const LoveSplit f = SplitEpisodes(no_demos, SmallConfig());
  EXPECT_EQ(f.heldout.size(), 4u);  // 20% of 20
  EXPECT_EQ(f.train.size(), 16u);
  EXPECT_EQ(SplitEpisodes(no_demos, SmallConfig()).heldout,
            f.heldout);  // seeded
}

TEST(LoveTrainingTest, ClusteringErrorStopsTrainingEarly) {
  SetComputeThreads(1);
  const TrajectoryDataset data = ToyDataset(16, 4, 7);
  auto config = SmallPipeline();
  config.mutable_love()->set_epochs(30);
  config.mutable_love()->set_stop_clustering_error(0.0);
  LoveRunOptions opt;
  opt.out_dir = FreshDir("early_stop");
  opt.progress = false;
  auto r = TrainLove(data, config, opt);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->stopped_early);
  EXPECT_TRUE(r->selection_is_clustering);
  EXPECT_LT(r->steps, r->total_steps);
  EXPECT_EQ(r->best_selection, 0.0);
  EXPECT_EQ(r->heldout_trajectories, 8);
  for (const char* f :
       {"love.pt", "love_manifest.pbtxt", "train.csv", "eval.csv",
        "loss_curve.svg", "clustering_error.svg", "config.pbtxt"}) {
    EXPECT_TRUE(FileExists(opt.out_dir + "/" + f)) << f;
  }

  // love.pt is the selected model and loads with its manifest
  auto trained = LoadTrainedLove(opt.out_dir);
  ASSERT_TRUE(trained.ok()) << trained.status();
  EXPECT_EQ(trained->manifest.obs_dim(), kObs);
  EXPECT_EQ(trained->manifest.level_names_size(), 2);
  EXPECT_EQ(trained->manifest.observation_stats().mean_size(), kObs);
  std::vector<int> heldout;
  for (int e = 0; e < data.num_episodes(); ++e) {
    if (data.episodes[e].split == 1) heldout.push_back(e);
  }
  EXPECT_EQ(HeldoutClusteringError(trained->love, data, heldout,
                                   config.preprocessing(),
                                   trained->manifest.observation_stats(), 22),
            0.0);

  // with labels that do not follow the behaviours, it never stops
  const TrajectoryDataset scrambled =
      ToyDataset(16, 4, 7, /*scramble_labels=*/true);
  config.mutable_love()->set_epochs(3);
  opt.out_dir = FreshDir("no_stop");
  auto n = TrainLove(scrambled, config, opt);
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_FALSE(n->stopped_early);
  EXPECT_EQ(n->steps, n->total_steps);
  EXPECT_GE(n->best_selection, 0.25);
}

TEST(LoveTrainingTest, ResumesBitExactlyAfterAStop) {
  SetComputeThreads(1);
  const TrajectoryDataset data = ToyDataset(16, 4, 9, /*scramble_labels=*/true);
  auto config = SmallPipeline();
  config.mutable_love()->set_epochs(
      4);  // 24 train / 8 = 3 steps per epoch, 12 steps

  LoveRunOptions whole;
  whole.out_dir = FreshDir("whole");
  whole.progress = false;
  auto a = TrainLove(data, config, whole);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_EQ(a->steps, 12);

  LoveRunOptions part = whole;
  part.out_dir = FreshDir("parts");
  part.stop_after_steps = 7;  // the last checkpoint is at step 6
  auto b1 = TrainLove(data, config, part);
  ASSERT_TRUE(b1.ok()) << b1.status();
  EXPECT_EQ(b1->steps, 7);
  part.stop_after_steps = -1;
  EXPECT_EQ(TrainLove(data, config, part).status().code(),
            absl::StatusCode::kFailedPrecondition);  // needs --resume
  // a torn newest checkpoint (as after kill -9 mid-write) is skipped: the
  // run resumes from step 3 and still ends bit-exactly where `whole` did
  const std::string newest = part.out_dir + "/checkpoints/ckpt-0000000006";
  ASSERT_TRUE(FileExists(newest + "/model.pt"));
  {
    auto bytes = ReadFile(newest + "/model.pt");
    ASSERT_TRUE(bytes.ok());
    (*bytes)[bytes->size() / 2] ^= 0x5a;
    ASSERT_TRUE(WriteFileAtomically(newest + "/model.pt", *bytes).ok());
  }
  part.resume = true;
  auto b2 = TrainLove(data, config, part);
  ASSERT_TRUE(b2.ok()) << b2.status();
  EXPECT_EQ(b2->steps, 12);
  EXPECT_EQ(b2->best_step, a->best_step);

  // identical loss logs (except timing) and identical selected models
  auto ta = CsvWriter::Read(whole.out_dir + "/train.csv");
  auto tb = CsvWriter::Read(part.out_dir + "/train.csv");
  ASSERT_TRUE(ta.ok() && tb.ok());
  ASSERT_EQ(ta->rows.size(), tb->rows.size());
  for (size_t i = 0; i < ta->rows.size(); ++i) {
    for (const char* col :
         {"step", "loss", "recon", "kl_m", "vq", "infocost_coef"}) {
      EXPECT_EQ(ta->rows[i][ta->Column(col)], tb->rows[i][tb->Column(col)])
          << col << " row " << i;
    }
  }
  auto ma = ReadFile(whole.out_dir + "/love.pt");
  auto mb = ReadFile(part.out_dir + "/love.pt");
  ASSERT_TRUE(ma.ok() && mb.ok());
  auto la = LoadTrainedLove(whole.out_dir);
  auto lb = LoadTrainedLove(part.out_dir);
  ASSERT_TRUE(la.ok() && lb.ok());
  const TrajectoryBatch batch = Pack(data, {0, 1, 2, 3});
  EXPECT_TRUE(torch::equal(la->love->Extract(batch).skill_logits,
                           lb->love->Extract(batch).skill_logits));
}

}  // namespace
}  // namespace vte
