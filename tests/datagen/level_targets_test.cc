// Level targets from a random policy to the steadiest best evaluation, on a
// fake Pusher run (a config and an evaluation log) and the real Pusher-v4.
#include "vte/datagen/level_targets.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/sac_config.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class LevelTargetsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    run_ = ::testing::TempDir() + "/level_targets_test_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(run_);
    fs::create_directories(run_);
    vte::v1::SacConfig cfg;
    cfg.mutable_off_policy()->set_env("pusher");
    ASSERT_TRUE(WriteTextProto(run_ + "/config.pbtxt", cfg).ok());
  }
  void TearDown() override { fs::remove_all(run_); }
  void WriteLog(const std::string& rows) {
    ASSERT_TRUE(WriteFileAtomically(run_ + "/eval.csv",
                                    "step,eval_return_mean,sample_return_mean,"
                                    "sample_return_std\n" +
                                        rows)
                    .ok());
  }
  std::string run_;
};

TEST_F(LevelTargetsTest, ExpertIsTheSteadiestBestAndLevelsSplitTheSpan) {
  // 30000 has the best mean but a wide spread; 40000 flips under its mean
  // action; 35000 is the steady expert
  WriteLog(
      "10000,-60,-62,3\n"
      "30000,-21,-20,9\n"
      "35000,-23,-24,1\n"
      "40000,-90,-22,1\n");
  auto t = DeriveRandomToExpertTargets(run_, 5, 3);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->env_id, "Pusher-v4");
  EXPECT_EQ(t->expert_step, 35000);
  EXPECT_EQ(t->expert_return, -24);
  // uniform actions in [-2, 2]: a large control cost, well below the expert
  EXPECT_LT(t->random_return, -60);
  ASSERT_EQ(t->targets.size(), 3u);
  const double span = t->expert_return - t->random_return;
  EXPECT_EQ(t->targets[0].first, "low");
  EXPECT_DOUBLE_EQ(t->targets[0].second, t->random_return + span / 4);
  EXPECT_DOUBLE_EQ(t->targets[1].second, t->random_return + span / 2);
  EXPECT_DOUBLE_EQ(t->targets[2].second, -24);
  // the same seed measures the same random return
  auto again = DeriveRandomToExpertTargets(run_, 5, 3);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->random_return, t->random_return);
}

TEST_F(LevelTargetsTest, AnExpertNoBetterThanRandomIsRefused) {
  WriteLog("10000,-400,-400,1\n");
  auto t = DeriveRandomToExpertTargets(run_, 3, 1);
  EXPECT_EQ(t.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(t.status().message(), HasSubstr("train longer"));
}

TEST_F(LevelTargetsTest, MalformedLogsNameTheFile) {
  ASSERT_TRUE(WriteFileAtomically(run_ + "/eval.csv", "step,eval\n1,2\n").ok());
  auto t = DeriveRandomToExpertTargets(run_, 3, 1);
  EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(t.status().message(), HasSubstr("eval.csv"));
  WriteLog("");
  EXPECT_EQ(DeriveRandomToExpertTargets(run_, 3, 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  fs::remove(run_ + "/config.pbtxt");
  EXPECT_FALSE(DeriveRandomToExpertTargets(run_, 3, 1).ok());
}

}  // namespace
}  // namespace vte
