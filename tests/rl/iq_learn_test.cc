// Conditional IQ-Learn: the critic loss terms on hand-made batches (values,
// signs, gradients, no bootstrap through terminations), the update raising
// the expert's Q above the policy's, a short conditional run on scripted
// Hopper levels whose policy acts differently under the two conditionings,
// a resumed run ending bit-exactly like an uninterrupted one, a warm start
// from a milestone in a fresh folder, and the choice of a run's actor on
// validation demonstrations.
#include "vte/rl/iq_learn.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/test_util/scripted_dataset.h"
#include "vte/eval/iq_actor_selection.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/rollout/validation_score.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::IqLearnConfig;

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/iq_learn_test_" + name;
  fs::remove_all(d);
  return d;
}

torch::Tensor Column(std::vector<float> v) {
  return torch::tensor(v).reshape({-1, 1});
}

// Rows 0-1 are policy transitions, rows 2-3 expert ones; rows 1 and 3
// terminate. With gamma 0.9: y = gamma (1 - d) V' = [0.9, 0, 1.8, 0] and
// the implicit reward Q - y = [0.1, 2, 3.2, 6].
struct HandBatch {
  torch::Tensor q = Column({1, 2, 5, 6});
  torch::Tensor v = Column({0.5, 1, 3, 4});
  torch::Tensor next_v = Column({1, 1, 2, 2});
  torch::Tensor terminated = Column({0, 1, 0, 1});
  torch::Tensor is_expert = Column({0, 0, 1, 1});
};

TEST(IqLearnLossTest, TermsMatchHandComputedValuesWithTheExpectedSigns) {
  HandBatch b;
  const auto v0 = IqCriticLoss(b.q, b.v, b.next_v, b.terminated, b.is_expert,
                               IqValueTerm::kV0, 0.9, 0.5);
  const auto value = IqCriticLoss(b.q, b.v, b.next_v, b.terminated, b.is_expert,
                                  IqValueTerm::kValue, 0.9, 0.5);
  for (const auto* t : {&v0, &value}) {
    for (const auto& x : {t->total, t->expert, t->value, t->chi2})
      EXPECT_TRUE(std::isfinite(x.item<double>()));
  }
  // -E_expert[Q - y]: negative when the expert's implicit reward is positive
  EXPECT_NEAR(v0.expert.item<double>(), -(3.2 + 6) / 2, 1e-5);
  EXPECT_LT(v0.expert.item<double>(), 0);
  // (1 - gamma) E_expert[V(s0)]
  EXPECT_NEAR(v0.value.item<double>(), 0.1 * (3 + 4) / 2, 1e-5);
  // E_all[V - y] = mean(-0.4, 1, 1.2, 4)
  EXPECT_NEAR(value.value.item<double>(), 5.8 / 4, 1e-5);
  // 1/(4 alpha) E_all[(Q - y)^2] >= 0, the same for both variants
  const double chi2 = (0.01 + 4 + 3.2 * 3.2 + 36) / 4 / (4 * 0.5);
  EXPECT_NEAR(v0.chi2.item<double>(), chi2, 1e-4);
  EXPECT_NEAR(value.chi2.item<double>(), chi2, 1e-4);
  EXPECT_NEAR(v0.total.item<double>(),
              v0.expert.item<double>() + v0.value.item<double>() + chi2, 1e-4);

  // both critics at once: each term is the mean over the two
  const auto twin =
      IqCriticLoss(torch::stack({b.q, b.q + 1}), b.v, b.next_v, b.terminated,
                   b.is_expert, IqValueTerm::kV0, 0.9, 0.5);
  EXPECT_NEAR(twin.expert.item<double>(), (-4.6 + -5.6) / 2, 1e-5);
}

TEST(IqLearnLossTest, GradientsRaiseExpertQLowerValuesAndIgnoreTerminalNextV) {
  for (IqValueTerm variant : {IqValueTerm::kV0, IqValueTerm::kValue}) {
    SCOPED_TRACE(variant == IqValueTerm::kV0 ? "v0" : "value");
    HandBatch b;
    b.q.set_requires_grad(true);
    b.v.set_requires_grad(true);
    b.next_v.set_requires_grad(true);
    auto t = IqCriticLoss(b.q, b.v, b.next_v, b.terminated, b.is_expert,
                          variant, 0.9, 0.5);
    // the expert term alone: descending it raises Q on expert rows only
    auto gq = torch::autograd::grad({t.expert}, {b.q}, {}, true)[0];
    EXPECT_EQ(gq[0].item<float>(), 0.0f);
    EXPECT_EQ(gq[1].item<float>(), 0.0f);
    EXPECT_LT(gq[2].item<float>(), 0.0f);
    EXPECT_LT(gq[3].item<float>(), 0.0f);
    // the value term: descending it lowers V (expert rows for v0, all rows
    // for value)
    auto gv = torch::autograd::grad({t.value}, {b.v}, {}, true)[0];
    EXPECT_GT(gv[2].item<float>(), 0.0f);
    EXPECT_GT(gv[3].item<float>(), 0.0f);
    if (variant == IqValueTerm::kV0) {
      EXPECT_EQ(gv[0].item<float>(), 0.0f);
    } else {
      EXPECT_GT(gv[0].item<float>(), 0.0f);
    }
    // no bootstrap through terminations
    auto gn = torch::autograd::grad({t.total}, {b.next_v}, {}, true)[0];
    EXPECT_EQ(gn[1].item<float>(), 0.0f);
    EXPECT_EQ(gn[3].item<float>(), 0.0f);
    EXPECT_NE(gn[0].item<float>(), 0.0f);
    EXPECT_NE(gn[2].item<float>(), 0.0f);
  }
}

ReplayBatch RandomBatch(int n, int obs, int act, int cond, double action) {
  ReplayBatch b;
  b.obs = torch::randn({n, obs});
  b.actions = action > 1 ? torch::rand({n, act}) * 2 - 1
                         : torch::full({n, act}, action);
  b.rewards = torch::zeros({n, 1});
  b.next_obs = torch::randn({n, obs});
  b.terminated = (torch::rand({n, 1}) < 0.1).to(torch::kFloat32);
  b.cond = torch::randn({n, cond});
  return b;
}

TEST(IqLearnTest, UpdatesStayFiniteAndRankTheExpertAboveThePolicy) {
  SetComputeThreads(1);
  torch::manual_seed(0);
  for (IqValueTerm variant : {IqValueTerm::kV0, IqValueTerm::kValue}) {
    IqLearnHyper h;
    h.hidden_width = 32;
    h.actor_lr = h.critic_lr = 1e-3;
    h.temperature = 0.01;
    h.value_term = variant;
    IqLearn iq(6, 2, 2, h);
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
    IqUpdateMetrics m;
    for (int i = 0; i < 300; ++i) {
      // the expert always pushes +0.7, the policy data is uniform
      const ReplayBatch p = RandomBatch(32, 6, 2, 2, 2.0);
      const ReplayBatch e = RandomBatch(32, 6, 2, 2, 0.7);
      auto step = iq.Update(p, e, gen);
      ASSERT_TRUE(step.ok()) << step.status();
      m = *step;
      ASSERT_TRUE(std::isfinite(m.critic_loss)) << i;
      ASSERT_TRUE(std::isfinite(m.actor_loss)) << i;
    }
    EXPECT_EQ(iq.updates(), 300);
    EXPECT_GT(m.q_expert, m.q_policy);
    EXPECT_GT(m.reward_expert, m.reward_policy);
    // the actor moved toward the expert's action
    const auto a =
        iq.Act(torch::randn({64, 6}), torch::randn({64, 2}), true, gen);
    EXPECT_GT(a.mean().item<float>(), 0.3f);
  }
}

IqLearnConfig SmallConfig(int64_t total) {
  IqLearnConfig c;
  c.mutable_off_policy()->set_env("hopper");
  c.mutable_off_policy()->set_seed(3);
  c.mutable_off_policy()->set_total_steps(total);
  c.mutable_off_policy()->set_learning_starts(200);
  c.mutable_off_policy()->set_hidden_width(32);
  c.mutable_off_policy()->set_hidden_layers(2);
  c.mutable_off_policy()->set_batch_size(32);
  c.mutable_off_policy()->set_actor_lr(1e-3);
  c.mutable_off_policy()->set_critic_lr(1e-3);
  c.set_temperature(0.01);
  c.mutable_off_policy()->set_gamma(0.99);
  c.mutable_off_policy()->set_tau(0.005);
  c.set_critic_loss(IqLearnConfig::V0);
  c.set_regularizer_alpha(0.5);
  c.mutable_off_policy()->set_buffer_capacity(20000);
  c.mutable_off_policy()->set_updates_per_step(1);
  c.set_actor_update_frequency(1);
  c.set_expert_episodes(IqLearnConfig::ALL_EPISODES);
  c.mutable_off_policy()->set_eval_every(total / 2);
  c.set_eval_episodes_per_demo(1);
  c.mutable_off_policy()->set_checkpoint_every(300);
  c.mutable_off_policy()->set_keep_checkpoints(2);
  c.mutable_off_policy()->set_save_eval_actors(true);
  c.mutable_off_policy()->set_torch_threads(1);
  return c;
}

// Inputs conditioned on the one-hot true level (Known-Abl) of `ds`.
void OneHotInputs(const TrajectoryDataset& ds, IqLearnInputs* in) {
  in->dataset = &ds;
  auto table = OneHotLevelConditioning(ds);
  ASSERT_TRUE(table.ok()) << table.status();
  in->conditioning = *table;
}

IqLearnRunOptions Options(const std::string& dir, bool resume,
                          int64_t stop_after) {
  IqLearnRunOptions o;
  o.out_dir = dir;
  o.resume = resume;
  o.stop_after_steps = stop_after;
  o.progress = false;
  return o;
}

TEST(IqLearnTest, ConfigValidationNamesTheField) {
  auto c = SmallConfig(1000);
  c.set_critic_loss(IqLearnConfig::CRITIC_LOSS_UNSPECIFIED);
  auto s = ValidateIqLearnConfig(c);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), ::testing::HasSubstr("critic_loss"));
  c = SmallConfig(1000);
  c.set_regularizer_alpha(0);
  EXPECT_THAT(ValidateIqLearnConfig(c).message(),
              ::testing::HasSubstr("regularizer_alpha"));
  c = SmallConfig(1000);
  c.set_expert_episodes(IqLearnConfig::EXPERT_EPISODES_UNSPECIFIED);
  EXPECT_THAT(ValidateIqLearnConfig(c).message(),
              ::testing::HasSubstr("expert_episodes"));
}

TEST(IqLearnTest, ShippedConfigsAreValidAndCarryThePapersValues) {
  struct Paper {
    const char* env;
    double actor_lr, critic_lr, temperature;
    IqLearnConfig::CriticLoss loss;
  };
  for (const Paper& p :
       {Paper{"hopper", 3e-5, 3e-5, 1e-12, IqLearnConfig::V0},
        Paper{"walker2d", 2e-4, 3e-5, 5e-3, IqLearnConfig::V0},
        Paper{"halfcheetah", 5e-5, 1e-4, 1e-12, IqLearnConfig::VALUE}}) {
    SCOPED_TRACE(p.env);
    auto c = ReadIqLearnConfig(std::string(VTE_SOURCE_DIR) +
                               "/configs/iq_learn_" + p.env + ".pbtxt");
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->off_policy().actor_lr(), p.actor_lr);
    EXPECT_EQ(c->off_policy().critic_lr(), p.critic_lr);
    EXPECT_EQ(c->temperature(), p.temperature);
    EXPECT_EQ(c->critic_loss(), p.loss);
    EXPECT_EQ(c->off_policy().batch_size(), 32);
    EXPECT_EQ(c->regularizer_alpha(), 0.5);
    EXPECT_EQ(c->off_policy().tau(), 0.005);
    EXPECT_EQ(c->off_policy().hidden_width(), 256);
    EXPECT_EQ(c->off_policy().hidden_layers(), 2);
  }
}

TEST(IqLearnTest, ConditioningTableRoundTripsExactly) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 3, 1, 20);
  ConditioningTable t;
  t.kind = v1::ModelManifest::EMBEDDING;
  t.dim = 3;
  Rng rng(4);
  for (int i = 0; i < ds.num_episodes() * 3; ++i)
    t.values.push_back(static_cast<float>(rng.Normal() * 1e3));
  const std::string dir = FreshDir("table");
  fs::create_directories(dir);
  ASSERT_TRUE(WriteConditioningCsv(dir + "/c.csv", ds, t).ok());
  auto back = ReadConditioningCsv(dir + "/c.csv", v1::ModelManifest::EMBEDDING);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->dim, 3);
  EXPECT_EQ(back->values, t.values);
  // one-hot levels; a wrong width is refused
  auto onehot = OneHotLevelConditioning(ds);
  ASSERT_TRUE(onehot.ok());
  EXPECT_EQ(onehot->dim, 2);
  EXPECT_EQ(onehot->Row(1)[1], 1.0f);
  t.values.pop_back();
  EXPECT_EQ(ValidateConditioning(t, ds).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(IqLearnTest, ShortConditionalRunActsDifferentlyPerConditioning) {
  // two scripted levels, +0.5 and -0.5 torques, conditioned on the one-hot
  // level: the trained policy must follow the conditioning on the same states
  const TrajectoryDataset ds = testing::ScriptedHopperDataset(
      {0.5, -0.5}, {"plus", "minus"}, /*per_level=*/8, /*held_out=*/3,
      /*max_steps=*/100);
  auto config = SmallConfig(3000);
  config.mutable_off_policy()->set_hidden_width(64);
  config.mutable_off_policy()->set_batch_size(64);
  config.mutable_off_policy()->set_learning_starts(500);
  config.mutable_off_policy()->set_eval_every(1500);
  config.mutable_off_policy()->set_checkpoint_every(3000);
  IqLearnInputs in;
  ASSERT_NO_FATAL_FAILURE(OneHotInputs(ds, &in));
  const std::string dir = FreshDir("conditional");
  const absl::Time t0 = absl::Now();
  const absl::Status s = TrainIqLearn(config, in, Options(dir, false, -1));
  ASSERT_TRUE(s.ok()) << s;
  std::fprintf(stderr, "3000 steps: %.1f s\n",
               absl::ToDoubleSeconds(absl::Now() - t0));

  auto actor = LoadActor(dir + "/policy.pt", 11 + 2, 3, 2, 64);
  ASSERT_TRUE(actor.ok()) << actor.status();
  const auto obs = torch::tensor(ds.observations).reshape({-1, 11});
  const int64_t n = obs.size(0);
  torch::NoGradGuard no_grad;
  const auto plus = (*actor)->Deterministic(
      torch::cat({obs, torch::tensor({1.0f, 0.0f}).expand({n, 2})}, -1));
  const auto minus = (*actor)->Deterministic(
      torch::cat({obs, torch::tensor({0.0f, 1.0f}).expand({n, 2})}, -1));
  const double gap = (plus - minus).mean().item<double>();
  std::fprintf(stderr, "mean action: plus %.3f, minus %.3f\n",
               plus.mean().item<float>(), minus.mean().item<float>());
  EXPECT_GT(gap, 0.3);

  // the run's artefacts
  auto log = CsvWriter::Read(dir + "/eval.csv");
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->rows.size(), 2u);
  EXPECT_GE(log->Column("return_plus"), 0);
  EXPECT_GE(log->Column("error_minus"), 0);
  EXPECT_TRUE(FileExists(dir + "/returns.svg"));
  EXPECT_TRUE(FileExists(dir + "/imitation_error.svg"));
  EXPECT_TRUE(FileExists(dir + "/actors/actor-0000001500.pt"));
  auto info = ReadIqLearnRunInfo(dir);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->conditioning(), v1::ModelManifest::ONE_HOT_LEVEL);
  EXPECT_EQ(info->cond_dim(), 2);
  fs::remove_all(dir);
}

std::vector<torch::Tensor> AgentParams(const std::string& ckpt_dir, int cond) {
  IqLearnHyper h;
  h.hidden_width = 32;
  IqLearn iq(11, cond, 3, h);
  EXPECT_TRUE(iq.Load(ckpt_dir + "/agent.pt").ok());
  std::vector<torch::Tensor> out;
  for (auto& p : iq.actor()->parameters()) out.push_back(p.detach().clone());
  for (auto& p : iq.critic()->parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST(IqLearnTest, ResumedRunEndsWithTheSameWeightsAsAnUninterruptedOne) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 4, 2, 60);
  const auto config = SmallConfig(1200);
  IqLearnInputs in;
  in.dataset = &ds;
  // an "embedding" conditioning: arbitrary vectors, not round numbers
  in.conditioning.kind = v1::ModelManifest::EMBEDDING;
  in.conditioning.dim = 3;
  Rng rng(9);
  for (int i = 0; i < ds.num_episodes() * 3; ++i)
    in.conditioning.values.push_back(static_cast<float>(rng.Normal()));
  const std::string a = FreshDir("straight");
  const std::string b = FreshDir("interrupted");
  ASSERT_TRUE(TrainIqLearn(config, in, Options(a, false, -1)).ok());
  // b: stopped after 600 steps (as if killed right after the checkpoint)...
  ASSERT_TRUE(TrainIqLearn(config, in, Options(b, false, 600)).ok());
  EXPECT_FALSE(FileExists(b + "/policy.pt"));
  // ...a new run without --resume refuses to overwrite it...
  EXPECT_EQ(TrainIqLearn(config, in, Options(b, false, -1)).code(),
            absl::StatusCode::kFailedPrecondition);
  // ...and the resume continues from conditioning.csv, without the table
  IqLearnInputs resume_in = in;
  resume_in.conditioning = {};
  ASSERT_TRUE(TrainIqLearn(config, resume_in, Options(b, true, -1)).ok());

  const std::string ckpt = "/checkpoints/ckpt-0000001200";
  auto pa = AgentParams(a + ckpt, 3);
  auto pb = AgentParams(b + ckpt, 3);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i)
    EXPECT_TRUE(torch::equal(pa[i], pb[i])) << i;
  EXPECT_EQ(*ReadFile(a + "/policy.pt"), *ReadFile(b + "/policy.pt"));
  auto ta = CsvWriter::Read(a + "/eval.csv");
  auto tb = CsvWriter::Read(b + "/eval.csv");
  ASSERT_TRUE(ta.ok() && tb.ok());
  ASSERT_EQ(ta->rows.size(), 2u);
  ASSERT_EQ(tb->rows.size(), 2u);
  for (const char* col : {"error_mean", "return_plus", "critic_loss"}) {
    const int c = ta->Column(col);
    for (size_t i = 0; i < ta->rows.size(); ++i)
      EXPECT_EQ(ta->rows[i][c], tb->rows[i][c]) << col;
  }
  // a torn newest checkpoint falls back to the previous one
  vte::v1::TrainingCheckpoint state;
  {
    std::ofstream f(b + ckpt + "/replay.bin", std::ios::app);
    f << "x";
  }
  auto latest = NewestValidCheckpoint(b, &state);
  ASSERT_TRUE(latest.ok());
  EXPECT_THAT(*latest, ::testing::EndsWith("ckpt-0000000900"));
  // resuming with another conditioning is refused
  IqLearnInputs other = in;
  other.conditioning.values[0] += 1.0f;
  EXPECT_EQ(TrainIqLearn(config, other, Options(b, true, -1)).code(),
            absl::StatusCode::kFailedPrecondition);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(IqLearnTest, RunStoppedBeforeItsFirstCheckpointRestartsWithItsTable) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 3, 1, 30);
  const auto config = SmallConfig(400);
  IqLearnInputs in;
  ASSERT_NO_FATAL_FAILURE(OneHotInputs(ds, &in));
  const std::string dir = FreshDir("early_stop");
  ASSERT_TRUE(TrainIqLearn(config, in, Options(dir, false, 100)).ok());
  EXPECT_TRUE(CheckpointDirsNewestFirst(dir).empty());
  // --resume without a checkpoint starts over, from the run's own table
  IqLearnInputs again = in;
  again.conditioning = {};
  ASSERT_TRUE(TrainIqLearn(config, again, Options(dir, true, -1)).ok());
  EXPECT_TRUE(FileExists(dir + "/policy.pt"));
  auto info = ReadIqLearnRunInfo(dir);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->conditioning(), v1::ModelManifest::ONE_HOT_LEVEL);
  fs::remove_all(dir);
}

TEST(IqLearnTest, FinishedRunResumesLongerButRefusesOtherSettings) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 3, 1, 30);
  auto config = SmallConfig(600);
  IqLearnInputs in;
  ASSERT_NO_FATAL_FAILURE(OneHotInputs(ds, &in));
  const std::string dir = FreshDir("lengthened");
  ASSERT_TRUE(TrainIqLearn(config, in, Options(dir, false, -1)).ok());
  // another learning rate is another run, not a continuation
  IqLearnConfig other_lr = config;
  other_lr.mutable_off_policy()->set_total_steps(900);
  other_lr.mutable_off_policy()->set_actor_lr(2e-3);
  const absl::Status refused =
      TrainIqLearn(other_lr, in, Options(dir, true, -1));
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(refused.message()),
              ::testing::HasSubstr("config.pbtxt"));
  // fewer steps than reached cannot be a resume
  IqLearnConfig shorter = config;
  shorter.mutable_off_policy()->set_total_steps(300);
  EXPECT_EQ(TrainIqLearn(shorter, in, Options(dir, true, -1)).code(),
            absl::StatusCode::kInvalidArgument);
  // more steps continue from the final checkpoint and are recorded
  IqLearnConfig longer = config;
  longer.mutable_off_policy()->set_total_steps(900);
  ASSERT_TRUE(TrainIqLearn(longer, in, Options(dir, true, -1)).ok());
  EXPECT_TRUE(FileExists(dir + "/checkpoints/ckpt-0000000900/state.pbtxt"));
  auto stored = ReadTextProto<IqLearnConfig>(dir + "/config.pbtxt");
  ASSERT_TRUE(stored.ok());
  EXPECT_EQ(stored->off_policy().total_steps(), 900);
  EXPECT_EQ(stored->off_policy().actor_lr(), config.off_policy().actor_lr());
  fs::remove_all(dir);
}

TEST(IqLearnTest, WarmStartFromAMilestoneContinuesTheRunInAFreshFolder) {
  const TrajectoryDataset ds =
      testing::ScriptedHopperDataset({0.5, -0.5}, {"plus", "minus"}, 3, 1, 30);
  auto config = SmallConfig(1200);
  config.mutable_off_policy()->set_eval_every(300);
  IqLearnInputs in;
  ASSERT_NO_FATAL_FAILURE(OneHotInputs(ds, &in));
  const std::string a = FreshDir("milestone_src");
  ASSERT_TRUE(TrainIqLearn(config, in, Options(a, false, 600)).ok());
  const std::string m = a + "/milestone";
  for (const char* f : {"agent.pt", "state.pbtxt", "config.pbtxt", "run.pbtxt",
                        "conditioning.csv", "eval.csv"}) {
    EXPECT_TRUE(FileExists(m + "/" + f)) << f;
  }
  EXPECT_FALSE(FileExists(m + "/replay.bin"));

  // a fresh machine: a new output folder, only the milestone
  const std::string b = FreshDir("milestone_dst");
  IqLearnRunOptions w = Options(b, false, -1);
  w.warm_start_dir = m;
  ASSERT_TRUE(TrainIqLearn(config, in, w).ok());
  EXPECT_TRUE(FileExists(b + "/policy.pt"));
  // the evaluation log goes on from the milestone's rows
  auto log = CsvWriter::Read(b + "/eval.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  std::vector<double> steps;
  for (const auto& row : log->rows) steps.push_back(row[0]);
  EXPECT_EQ(steps, (std::vector<double>{300, 600, 900, 1200}));
  // updates paused while the empty buffer refilled (learning_starts steps)
  IqLearn iq(11, 2, 3, IqLearnHyper::FromConfig(config));
  ASSERT_TRUE(iq.Load(b + "/checkpoints/ckpt-0000001200/agent.pt").ok());
  EXPECT_EQ(iq.updates(), (600 - 200) + (1200 - 600 - 200));

  // another setting is another run, not this one's continuation
  IqLearnConfig other = config;
  other.mutable_off_policy()->set_critic_lr(5e-4);
  IqLearnRunOptions o = Options(FreshDir("milestone_other"), false, -1);
  o.warm_start_dir = m;
  EXPECT_EQ(TrainIqLearn(other, in, o).code(),
            absl::StatusCode::kFailedPrecondition);
  // a torn milestone is refused
  {
    std::ofstream f(m + "/agent.pt", std::ios::app);
    f << "x";
  }
  IqLearnRunOptions t = Options(FreshDir("milestone_torn"), false, -1);
  t.warm_start_dir = m;
  EXPECT_EQ(TrainIqLearn(config, in, t).code(), absl::StatusCode::kDataLoss);

  // a run checkpointed without a milestone gets one when it is resumed
  fs::remove_all(m);
  ASSERT_TRUE(TrainIqLearn(config, in, Options(a, true, 0)).ok());
  EXPECT_TRUE(FileExists(m + "/agent.pt"));
  for (const char* d : {"milestone_src", "milestone_dst", "milestone_other",
                        "milestone_torn"}) {
    fs::remove_all(FreshDir(d));
  }
}

TEST(IqActorSelectionTest, KeepsTheActorWithTheLowestValidationError) {
  const TrajectoryDataset ds = testing::ScriptedHopperDataset(
      {0.5, -0.5}, {"plus", "minus"}, /*per_level=*/5, /*held_out=*/2,
      /*max_steps=*/40);
  auto config = SmallConfig(1200);
  config.mutable_off_policy()->set_eval_every(400);
  config.mutable_off_policy()->set_checkpoint_every(1200);
  IqLearnInputs in;
  ASSERT_NO_FATAL_FAILURE(OneHotInputs(ds, &in));
  const std::string dir = FreshDir("select");
  ASSERT_TRUE(TrainIqLearn(config, in, Options(dir, false, -1)).ok());

  IqActorSelectionOptions o;
  o.run_dir = dir;
  o.validation_demos_per_level = 2;
  auto chosen = SelectIqActor(ds, o);
  ASSERT_TRUE(chosen.ok()) << chosen.status();
  ASSERT_EQ(chosen->scores.size(), 3u);  // actors of steps 400, 800, 1200
  EXPECT_EQ(chosen->scores[0].first, 400);
  EXPECT_EQ(chosen->scores[2].first, 1200);
  double lowest = 1e9;
  for (const auto& [step, score] : chosen->scores) {
    lowest = std::min(lowest, score);
    ASSERT_TRUE(std::isfinite(score)) << step;
  }
  EXPECT_EQ(chosen->score, lowest);

  // the score is the closed-loop error on the last two training episodes
  // of each level (never a held-out one), recomputed here independently
  const std::vector<int> validation =
      ValidationEpisodes(ds, TrainingEpisodes(ds), 2);
  ASSERT_EQ(validation.size(), 4u);
  std::vector<Demonstration> demos;
  for (int e : validation) {
    EXPECT_EQ(ds.episodes[e].split, 0);
    const auto row = in.conditioning.Row(e);
    demos.push_back({e, ds.episodes[e].level, ds.episodes[e].ret,
                     std::vector<float>(row.begin(), row.end())});
  }
  auto actor = LoadActor(dir + "/selected_policy.pt", 11 + 2, 3, 2, 32);
  ASSERT_TRUE(actor.ok()) << actor.status();
  auto r = EvaluateImitation(
      "Hopper-v4", demos, 1, kValidationSeedBase, 2,
      [&](const torch::Tensor& obs, const torch::Tensor& c) {
        torch::NoGradGuard no_grad;
        return (*actor)->Deterministic(torch::cat({obs, c}, -1));
      });
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->overall.error_mean, chosen->score);
  // the copy is the chosen actor's file, byte for byte
  auto copied = ReadFile(dir + "/selected_policy.pt");
  auto original =
      ReadFile(dir + "/actors/" + StepName("actor", chosen->step, ".pt"));
  ASSERT_TRUE(copied.ok() && original.ok());
  EXPECT_EQ(*copied, *original);
  auto csv = CsvWriter::Read(dir + "/actor_selection.csv");
  ASSERT_TRUE(csv.ok()) << csv.status();
  EXPECT_EQ(csv->rows.size(), 3u);

  // only the multiples of `every`; bad options and missing actors are named
  o.every = 800;
  chosen = SelectIqActor(ds, o);
  ASSERT_TRUE(chosen.ok()) << chosen.status();
  ASSERT_EQ(chosen->scores.size(), 1u);
  EXPECT_EQ(chosen->step, 800);
  o.every = 0;
  o.validation_demos_per_level = 0;
  EXPECT_EQ(SelectIqActor(ds, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o.validation_demos_per_level = 2;
  fs::remove_all(dir + "/actors");
  auto none = SelectIqActor(ds, o);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(none.status().message(), ::testing::HasSubstr("actors"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vte
