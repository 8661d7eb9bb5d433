// SAC: the update on edge cases, entropy tuning, bit-exact resume, torn
// checkpoints, and short real training runs.
#include "vte/rl/sac.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "vte/env/tasks.h"
#include "vte/rl/sac_training.h"
#include "vte/util/csv_writer.h"
#include "vte/util/random.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

vte::v1::SacConfig SmallConfig(const std::string& env, int64_t total) {
  vte::v1::SacConfig c;
  c.mutable_off_policy()->set_env(env);
  c.mutable_off_policy()->set_seed(3);
  c.mutable_off_policy()->set_total_steps(total);
  c.mutable_off_policy()->set_learning_starts(200);
  c.mutable_off_policy()->set_hidden_width(32);
  c.mutable_off_policy()->set_hidden_layers(2);
  c.mutable_off_policy()->set_batch_size(32);
  c.mutable_off_policy()->set_actor_lr(1e-3);
  c.mutable_off_policy()->set_critic_lr(1e-3);
  c.set_alpha_lr(1e-3);
  c.mutable_off_policy()->set_gamma(0.99);
  c.mutable_off_policy()->set_tau(0.005);
  c.mutable_off_policy()->set_buffer_capacity(20000);
  c.mutable_off_policy()->set_updates_per_step(1);
  c.set_policy_frequency(1);
  c.set_autotune_alpha(true);
  c.set_init_alpha(1.0);
  c.set_target_entropy_scale(1.0);
  c.mutable_off_policy()->set_eval_every(total / 2);
  c.set_eval_episodes(2);
  c.mutable_off_policy()->set_checkpoint_every(300);
  c.mutable_off_policy()->set_keep_checkpoints(3);
  c.mutable_off_policy()->set_save_eval_actors(true);
  c.mutable_off_policy()->set_torch_threads(1);
  return c;
}

SacRunOptions Options(const std::string& dir, bool resume, int64_t stop_after) {
  SacRunOptions o;
  o.out_dir = dir;
  o.resume = resume;
  o.stop_after_steps = stop_after;
  o.progress = false;
  return o;
}

std::string FreshDir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/sac_test_" + name;
  fs::remove_all(d);
  return d;
}

std::vector<torch::Tensor> ActorParams(const std::string& ckpt_dir, int obs,
                                       int act) {
  SacHyper h;
  h.hidden_width = 32;
  Sac sac(obs, act, h);
  EXPECT_TRUE(sac.Load(ckpt_dir + "/agent.pt").ok());
  std::vector<torch::Tensor> out;
  for (auto& p : sac.actor()->parameters()) out.push_back(p.detach().clone());
  for (auto& p : sac.critic()->parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST(SacTest, UpdateIsFiniteWhenEveryTransitionTerminates) {
  torch::manual_seed(0);
  SacHyper h;
  h.hidden_width = 16;
  Sac sac(5, 2, h);
  ReplayBatch b;
  b.obs = torch::randn({8, 5});
  b.actions = torch::rand({8, 2}) * 2 - 1;
  b.rewards = torch::randn({8, 1});
  b.next_obs = torch::randn({8, 5});
  b.terminated = torch::ones({8, 1});
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  for (int i = 0; i < 20; ++i) {
    auto m = sac.Update(b, gen);
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_TRUE(std::isfinite(m->critic_loss));
    EXPECT_TRUE(std::isfinite(m->actor_loss));
    EXPECT_TRUE(std::isfinite(m->alpha));
  }
  for (auto& p : sac.actor()->parameters())
    EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
}

TEST(SacTest, TerminalTransitionsDoNotBootstrap) {
  // with gamma * (1 - d) = 0 the critic must regress on the reward alone
  torch::manual_seed(0);
  SacHyper h;
  h.hidden_width = 32;
  h.critic_lr = 3e-3;
  Sac sac(3, 1, h);
  ReplayBatch b;
  b.obs = torch::randn({64, 3});
  b.actions = torch::zeros({64, 1});
  b.rewards = torch::full({64, 1}, 5.0);
  b.next_obs = torch::randn({64, 3});
  b.terminated = torch::ones({64, 1});
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  for (int i = 0; i < 600; ++i) ASSERT_TRUE(sac.Update(b, gen).ok());
  auto q = sac.critic()->forward(b.obs, b.actions);
  EXPECT_NEAR(q.mean().item<double>(), 5.0, 0.3);
}

TEST(SacTest, EntropyCoefficientMovesTowardItsTarget) {
  // a policy far more random than the target entropy -|A| makes alpha fall
  torch::manual_seed(0);
  SacHyper h;
  h.hidden_width = 16;
  h.alpha_lr = 1e-2;
  Sac sac(4, 3, h);
  ReplayBatch b;
  b.obs = torch::randn({32, 4});
  b.actions = torch::rand({32, 3}) * 2 - 1;
  b.rewards = torch::zeros({32, 1});
  b.next_obs = torch::randn({32, 4});
  b.terminated = torch::zeros({32, 1});
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  EXPECT_DOUBLE_EQ(sac.alpha(), 1.0);
  EXPECT_DOUBLE_EQ(sac.target_entropy(), -3.0);
  SacUpdateMetrics m;
  for (int i = 0; i < 50; ++i) {
    auto step = sac.Update(b, gen);
    ASSERT_TRUE(step.ok()) << step.status();
    m = *step;
  }
  EXPECT_GT(m.entropy, sac.target_entropy());
  EXPECT_LT(sac.alpha(), 0.7);
}

TEST(SacTest, ConfigValidationNamesTheField) {
  auto c = SmallConfig("hopper", 1000);
  c.mutable_off_policy()->set_batch_size(0);
  auto s = ValidateSacConfig(c);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), ::testing::HasSubstr("batch_size"));
  c = SmallConfig("ant", 1000);
  EXPECT_THAT(ValidateSacConfig(c).message(), ::testing::HasSubstr("env"));
}

// Trains `env` for 1200 steps straight and with a stop after 600 and a
// resume; both must end with the same weights and evaluations.
void ExpectResumeIsBitExact(const std::string& env, int obs, int act) {
  const auto config = SmallConfig(env, 1200);
  const std::string a = FreshDir(env + "_straight");
  const std::string b = FreshDir(env + "_interrupted");
  SacRunOptions oa = Options(a, false, -1);
  ASSERT_TRUE(TrainSac(config, oa).ok());
  // b: stopped after 600 steps (as if killed right after the checkpoint)...
  SacRunOptions ob = Options(b, false, 600);
  ASSERT_TRUE(TrainSac(config, ob).ok());
  // ...a new run without --resume refuses to overwrite it...
  EXPECT_EQ(TrainSac(config, ob).code(), absl::StatusCode::kFailedPrecondition);
  // ...and --resume continues to the end
  SacRunOptions resume = Options(b, true, -1);
  ASSERT_TRUE(TrainSac(config, resume).ok());

  const std::string ckpt = "/checkpoints/ckpt-0000001200";
  auto pa = ActorParams(a + ckpt, obs, act);
  auto pb = ActorParams(b + ckpt, obs, act);
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i)
    EXPECT_TRUE(torch::equal(pa[i], pb[i])) << i;
  // the evaluation logs agree too
  auto ta = CsvWriter::Read(a + "/eval.csv");
  auto tb = CsvWriter::Read(b + "/eval.csv");
  ASSERT_TRUE(ta.ok() && tb.ok());
  ASSERT_EQ(ta->rows.size(), tb->rows.size());
  const int col = ta->Column("eval_return_mean");
  for (size_t i = 0; i < ta->rows.size(); ++i)
    EXPECT_EQ(ta->rows[i][col], tb->rows[i][col]);
}

TEST(SacTest, ResumedRunEndsWithTheSameWeightsAsAnUninterruptedOne) {
  ExpectResumeIsBitExact("hopper", 11, 3);
}

// Pusher's observation lags the state by a substep, so the checkpoint must
// carry it; its actions live in [-2, 2].
TEST(SacTest, PusherResumesBitExactlyFromItsCheckpointedObservation) {
  ExpectResumeIsBitExact("pusher", 23, 7);
}

TEST(SacTest, ActionsFillTheTasksActionBox) {
  auto env = MakeEnv("pusher");
  ASSERT_TRUE(env.ok());
  SacHyper h;
  h.hidden_width = 32;
  Sac sac(23, 7, h);
  sac.actor()->SetActionBox((*env)->spec().action_low,
                            (*env)->spec().action_high);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
  torch::NoGradGuard no_grad;
  const torch::Tensor a = sac.Act(torch::randn({256, 23}), false, gen);
  EXPECT_LE(a.abs().max().item<float>(), 2.0f);
  EXPECT_GT(a.abs().max().item<float>(), 1.0f);
}

TEST(SacTest, TornCheckpointIsDetectedAndThePreviousOneUsed) {
  const auto config = SmallConfig("hopper", 1200);
  const std::string d = FreshDir("torn");
  SacRunOptions o = Options(d, false, 900);
  ASSERT_TRUE(TrainSac(config, o).ok());
  auto latest = LatestValidCheckpoint(d);
  ASSERT_TRUE(latest.ok());
  EXPECT_THAT(*latest, ::testing::EndsWith("ckpt-0000000900"));
  // flip bytes in the newest checkpoint's replay buffer
  {
    std::fstream f(*latest + "/replay.bin",
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.write("garbage!", 8);
  }
  latest = LatestValidCheckpoint(d);
  ASSERT_TRUE(latest.ok());
  EXPECT_THAT(*latest, ::testing::EndsWith("ckpt-0000000600"));
  // an unfinished .tmp folder is never picked
  fs::create_directories(d + "/checkpoints/ckpt-0000001500.tmp");
  EXPECT_THAT(*LatestValidCheckpoint(d),
              ::testing::EndsWith("ckpt-0000000600"));
  // and resuming works from it
  SacRunOptions resume = Options(d, true, -1);
  EXPECT_TRUE(TrainSac(config, resume).ok());
  EXPECT_THAT(*LatestValidCheckpoint(d),
              ::testing::EndsWith("ckpt-0000001200"));
}

}  // namespace
}  // namespace vte

namespace vte {
namespace {

TEST(SacTest, WarmStartFromAMilestoneContinuesTheStepCounter) {
  const auto config = SmallConfig("hopper", 1200);
  const std::string a = FreshDir("milestone_src");
  SacRunOptions o = Options(a, false, 600);
  ASSERT_TRUE(TrainSac(config, o).ok());
  ASSERT_TRUE(std::filesystem::exists(a + "/milestone/agent.pt"));
  EXPECT_FALSE(std::filesystem::exists(a + "/milestone/replay.bin"));
  // a fresh machine: a new output folder, only the milestone
  const std::string b = FreshDir("milestone_dst");
  SacRunOptions w = Options(b, true, -1);
  w.warm_start_dir = a + "/milestone";
  ASSERT_TRUE(TrainSac(config, w).ok());
  EXPECT_THAT(*LatestValidCheckpoint(b),
              ::testing::EndsWith("ckpt-0000001200"));
  // updates paused while the buffer refilled (learning_starts steps), then ran
  SacHyper h;
  h.hidden_width = 32;
  Sac sac(11, 3, h);
  ASSERT_TRUE(sac.Load(b + "/checkpoints/ckpt-0000001200/agent.pt").ok());
  EXPECT_EQ(sac.updates(), (600 - 200) + (1200 - 600 - 200));
  // a torn milestone is refused
  {
    std::ofstream f(a + "/milestone/agent.pt", std::ios::app);
    f << "x";
  }
  const std::string c = FreshDir("milestone_torn");
  SacRunOptions t = Options(c, true, -1);
  t.warm_start_dir = a + "/milestone";
  EXPECT_EQ(TrainSac(config, t).code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace vte
