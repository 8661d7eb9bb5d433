// The checkpoint pieces SAC and conditional IQ-Learn share: a captured run
// state restores to the same counters, random streams and simulator, and a
// written checkpoint verifies and reads back. (The resume-equals-
// uninterrupted tests of both algorithms cover the whole loop.)
#include "vte/train/online_run_state.h"

#include <ATen/CPUGeneratorImpl.h>
#include <gmock/gmock.h>
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "tests/data/dataset_fixture.h"
#include "vte/env/tasks.h"
#include "vte/nn/module_archive.h"
#include "vte/train/checkpoint_folder.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using vte::v1::TrainingCheckpoint;
using OnlineRunStateTest = data_testing::TempDirTest;

TEST_F(OnlineRunStateTest, CapturedStateRestoresEveryStream) {
  auto env = MakeEnv("hopper");
  ASSERT_TRUE(env.ok());
  (*env)->Reset(4);
  ASSERT_TRUE((*env)->Step(std::vector<double>{0.3, -0.2, 0.1}).ok());
  Rng rng(11);
  rng.Uniform(0, 1);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(5);
  const OnlineRunState run{1200, 7, 33, 51.5, 310.0, 290.0, 42.0};
  const TrainingCheckpoint c = CaptureRunState(run, rng, gen, **env, 99.0);
  EXPECT_EQ(c.step(), 1200);
  EXPECT_EQ(c.wall_seconds(), 99.0);

  // what each stream produces next, then the same after a restore
  const double u = rng.Uniform(0, 1);
  const double n = torch::randn({1}, gen).item<double>();
  const auto obs = (*env)->Step(std::vector<double>{0.0, 0.0, 0.0});
  ASSERT_TRUE(obs.ok());
  const double x0 = (*env)->observation()[0];

  auto env2 = MakeEnv("hopper");
  ASSERT_TRUE(env2.ok());
  (*env2)->Reset(9);
  Rng rng2(0);
  at::Generator gen2 = at::make_generator<at::CPUGeneratorImpl>(0);
  OnlineRunState back;
  ASSERT_TRUE(RestoreRunState(c, &back, &rng2, gen2, env2->get()).ok());
  EXPECT_EQ(back.step, 1200);
  EXPECT_EQ(back.episodes, 7);
  EXPECT_EQ(back.episode_length, 33);
  EXPECT_EQ(back.episode_return, 51.5);
  EXPECT_EQ(back.last_eval, 310.0);
  EXPECT_EQ(back.last_train, 290.0);
  EXPECT_EQ(back.wall_before, 99.0);
  EXPECT_EQ(rng2.Uniform(0, 1), u);
  EXPECT_EQ(torch::randn({1}, gen2).item<double>(), n);
  ASSERT_TRUE((*env2)->Step(std::vector<double>{0.0, 0.0, 0.0}).ok());
  EXPECT_EQ((*env2)->observation()[0], x0);
}

TEST_F(OnlineRunStateTest, CheckpointCarriesTheObservationOfLaggingTasks) {
  for (const char* id : {"pusher", "humanoidstandup"}) {
    auto env = MakeEnv(id);
    ASSERT_TRUE(env.ok());
    (*env)->Reset(4);
    Rng act_rng(2);
    std::vector<double> a((*env)->spec().act_dim);
    for (int t = 0; t < 5; ++t) {
      for (double& x : a) x = act_rng.Uniform(-0.3, 0.3);
      ASSERT_TRUE((*env)->Step(a).ok());
    }
    Rng rng(1);
    at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(1);
    // through the text format, as checkpoints are stored
    std::string text;
    ASSERT_TRUE(google::protobuf::TextFormat::PrintToString(
        CaptureRunState(OnlineRunState{}, rng, gen, **env, 0.0), &text));
    TrainingCheckpoint c;
    ASSERT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &c));

    auto env2 = MakeEnv(id);
    ASSERT_TRUE(env2.ok());
    OnlineRunState back;
    ASSERT_TRUE(RestoreRunState(c, &back, &rng, gen, env2->get()).ok());
    EXPECT_EQ(std::vector<double>((*env2)->observation().begin(),
                                  (*env2)->observation().end()),
              std::vector<double>((*env)->observation().begin(),
                                  (*env)->observation().end()))
        << id;
  }
}

TEST_F(OnlineRunStateTest, WrittenCheckpointVerifiesAndReadsBack) {
  auto env = MakeEnv("hopper");
  ASSERT_TRUE(env.ok());
  (*env)->Reset(1);
  Rng rng(2);
  at::Generator gen = at::make_generator<at::CPUGeneratorImpl>(3);
  ReplayBuffer buffer(8, 2, 1);
  buffer.Add(std::vector<float>{1, 2}, std::vector<float>{0.5f}, 1.0f,
             std::vector<float>{3, 4}, false);
  torch::nn::Linear agent(2, 1);
  OnlineRunState run;
  run.step = 500;
  TrainingCheckpoint c = CaptureRunState(run, rng, gen, **env, 1.0);
  c.set_episode_demo(4);               // an algorithm's own field rides along
  vte::v1::TrainingCheckpoint config;  // any message stands for the config
  config.set_step(77);
  auto dir = WriteOnlineCheckpoint(
      Path("run"), &c,
      [&](const std::string& p) {
        return SaveModuleAtomically(*agent, "agent", p);
      },
      buffer, config, 2);
  ASSERT_TRUE(dir.ok()) << dir.status();
  EXPECT_EQ(c.files_size(), 2);

  TrainingCheckpoint read;
  auto newest = NewestValidCheckpoint(Path("run"), &read);
  ASSERT_TRUE(newest.ok()) << newest.status();
  EXPECT_EQ(*newest, *dir);
  EXPECT_EQ(read.step(), 500);
  EXPECT_EQ(read.episode_demo(), 4);
  EXPECT_THAT(read.config_text(), HasSubstr("step: 77"));
  torch::nn::Linear loaded(2, 1);
  ReplayBuffer buffer2(8, 2, 1);
  ASSERT_TRUE(ReadOnlineCheckpointFiles(
                  *dir,
                  [&](const std::string& p) {
                    return LoadModuleChecked(*loaded, "agent", p);
                  },
                  &buffer2)
                  .ok());
  EXPECT_TRUE(torch::equal(loaded->weight, agent->weight));
  EXPECT_EQ(buffer2.size(), 1);

  // a new run never overwrites it; a resume may
  const absl::Status refused = RefuseToOverwrite(Path("run"), true, false);
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(refused.message(), HasSubstr("--resume"));
  EXPECT_TRUE(RefuseToOverwrite(Path("run"), true, true).ok());
  EXPECT_TRUE(RefuseToOverwrite(Path("run"), false, false).ok());
}

}  // namespace
}  // namespace vte
