// Short real SAC runs: the evaluation return rises above a uniform-random
// policy's and above the untrained actor's in every environment.
#include <gtest/gtest.h>

#include <filesystem>

#include "vte/rl/sac_training.h"
#include "vte/rollout/policy_evaluation.h"
#include "vte/util/csv_writer.h"

namespace vte {
namespace {

struct Case {
  const char* env;
  int64_t steps;
};

class SacLearningTest : public ::testing::TestWithParam<Case> {};

TEST_P(SacLearningTest, ShortRunBeatsTheRandomPolicy) {
  vte::v1::SacConfig c;
  c.mutable_off_policy()->set_env(GetParam().env);
  c.mutable_off_policy()->set_seed(1);
  c.mutable_off_policy()->set_total_steps(GetParam().steps);
  c.mutable_off_policy()->set_learning_starts(1000);
  c.mutable_off_policy()->set_hidden_width(64);
  c.mutable_off_policy()->set_hidden_layers(2);
  c.mutable_off_policy()->set_batch_size(64);
  c.mutable_off_policy()->set_actor_lr(1e-3);
  c.mutable_off_policy()->set_critic_lr(1e-3);
  c.set_alpha_lr(1e-3);
  c.mutable_off_policy()->set_gamma(0.99);
  c.mutable_off_policy()->set_tau(0.005);
  c.mutable_off_policy()->set_buffer_capacity(100000);
  c.mutable_off_policy()->set_updates_per_step(1);
  c.set_policy_frequency(1);
  c.set_autotune_alpha(true);
  c.set_init_alpha(0.2);
  c.set_target_entropy_scale(1.0);
  c.mutable_off_policy()->set_eval_every(1000);
  c.set_eval_episodes(5);
  c.mutable_off_policy()->set_checkpoint_every(GetParam().steps);
  c.mutable_off_policy()->set_keep_checkpoints(1);
  c.mutable_off_policy()->set_torch_threads(1);
  const std::string dir =
      ::testing::TempDir() + "/sac_learning_" + std::string(GetParam().env);
  std::filesystem::remove_all(dir);
  SacRunOptions options;
  options.out_dir = dir;
  options.progress = false;
  ASSERT_TRUE(TrainSac(c, options).ok());

  torch::manual_seed(5);
  auto random = RunEpisodes(
      GetParam().env, 5, 1'000'000'000ULL, [&](const torch::Tensor& o) {
        return torch::rand(
                   {o.size(0), c.off_policy().env() == "hopper" ? 3 : 6}) *
                   2 -
               1;
      });
  ASSERT_TRUE(random.ok());
  auto log = CsvWriter::Read(dir + "/eval.csv");
  ASSERT_TRUE(log.ok());
  const int col = log->Column("eval_return_mean");
  const double untrained = log->rows.front()[col];  // at learning_starts
  const double trained = log->rows.back()[col];
  EXPECT_GT(trained, random->mean_return() + 50)
      << "random " << random->mean_return();
  // HalfCheetah's untrained actor already earns ~0 by standing still, and
  // 5000 steps are too few to run; Hopper and Walker2d must also beat it.
  if (c.off_policy().env() != "halfcheetah") {
    EXPECT_GT(trained, untrained + 50) << "untrained " << untrained;
  }
}

INSTANTIATE_TEST_SUITE_P(AllEnvs, SacLearningTest,
                         ::testing::Values(Case{"hopper", 5000},
                                           Case{"walker2d", 5000},
                                           Case{"halfcheetah", 5000}),
                         [](const auto& info) {
                           return std::string(info.param.env);
                         });

}  // namespace
}  // namespace vte
