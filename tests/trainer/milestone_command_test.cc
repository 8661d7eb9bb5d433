// vte-trainer milestone as the training scripts call it: the real binary on
// fake run folders (tiny files standing in for the networks), with the
// tree's paper numbers giving the SAC level targets.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "tests/data/dataset_fixture.h"
#include "tests/trainer/trainer_process.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/v1/checkpoint.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::RunTrainer;

class MilestoneCommandTest : public data_testing::TempDirTest {
 protected:
  static void Write(const std::string& path, const std::string& text) {
    ASSERT_TRUE(MakeDirectories(fs::path(path).parent_path().string()).ok());
    ASSERT_TRUE(WriteFileAtomically(path, text).ok()) << path;
  }
  // <runs>/sac_hopper at step 3000: Hopper's levels are 409, 885 and 3207,
  // so the actors of the 400 and 3100 evaluations are kept, not 2000's.
  void WriteSacRun() {
    const std::string run = Path("runs/sac_hopper");
    Write(run + "/milestone/agent.pt", "agent");
    vte::v1::TrainingCheckpoint c;
    c.set_step(3000);
    ASSERT_TRUE(
        AddFileDigest(run + "/milestone", "agent.pt", c.mutable_files()).ok());
    ASSERT_TRUE(WriteTextProto(run + "/milestone/state.pbtxt", c).ok());
    Write(run + "/eval.csv",
          "step,sample_return_mean\n1000,400\n2000,2000\n3000,3100\n");
    for (int step : {1000, 2000, 3000})
      Write(run + "/actors/" + StepName("actor", step, ".pt"), "actor");
    Write(run + "/config.pbtxt", "env: \"Hopper-v4\"\n");
  }
  std::string Flags(const std::string& kind, const std::string& runs) const {
    return absl::StrCat("--kind ", kind, " --runs ", Path(runs), " --store ",
                        Path("store_" + kind));
  }
};

TEST_F(MilestoneCommandTest, SaveListRestoreOfASacRun) {
  WriteSacRun();
  Write(Path("runs/sac_walker2d/eval.csv"), "step,sample_return_mean\n");
  const auto saved = RunTrainer(
      absl::StrCat("milestone save ", Flags("sac", "runs"), " --paper_numbers ",
                   VTE_SOURCE_DIR, "/configs/paper_numbers.pbtxt"));
  ASSERT_EQ(saved.rc, 0) << saved.output;
  EXPECT_THAT(saved.output, HasSubstr("sac_walker2d has no milestone yet"));
  EXPECT_THAT(saved.output, HasSubstr("2 actors"));
  const std::string stored = Path("store_sac/hopper");
  EXPECT_TRUE(fs::exists(stored + "/actors/actor-0000001000.pt"));
  EXPECT_FALSE(fs::exists(stored + "/actors/actor-0000002000.pt"));
  EXPECT_TRUE(fs::exists(stored + "/actors/actor-0000003000.pt"));
  EXPECT_TRUE(fs::exists(stored + "/config.pbtxt"));
  EXPECT_FALSE(fs::exists(Path("store_sac/walker2d")));

  const auto listed = RunTrainer(
      absl::StrCat("milestone list --kind sac --store ", Path("store_sac")));
  ASSERT_EQ(listed.rc, 0) << listed.output;
  EXPECT_THAT(listed.output, HasSubstr("hopper"));
  EXPECT_THAT(listed.output, HasSubstr("3000"));

  // stdout is only the folder to warm-start from
  const auto restored =
      RunTrainer(absl::StrCat("milestone restore ", Flags("sac", "fresh"),
                              " --name hopper"),
                 /*with_stderr=*/false);
  ASSERT_EQ(restored.rc, 0);
  EXPECT_EQ(restored.output, fs::absolute(stored).string() + "\n");
  const auto none =
      RunTrainer(absl::StrCat("milestone restore ", Flags("sac", "fresh"),
                              " --name pusher"),
                 /*with_stderr=*/false);
  ASSERT_EQ(none.rc, 0);
  EXPECT_EQ(none.output, "");
}

TEST_F(MilestoneCommandTest, PipelineRestoreCopiesTheRunForAFreshMachine) {
  Write(Path("runs/pipeline_hopper/pipeline.pbtxt"),
        "stage_seconds { key: \"love\" value: 3 }\n");
  Write(Path("runs/pipeline_hopper/love/love.pt"), "love");
  const auto saved =
      RunTrainer(absl::StrCat("milestone save ", Flags("pipeline", "runs")));
  ASSERT_EQ(saved.rc, 0) << saved.output;
  const auto restored =
      RunTrainer(absl::StrCat("milestone restore ", Flags("pipeline", "fresh"),
                              " --name hopper"),
                 /*with_stderr=*/false);
  ASSERT_EQ(restored.rc, 0);
  EXPECT_EQ(restored.output, "");
  auto love = ReadFile(Path("fresh/pipeline_hopper/love/love.pt"));
  ASSERT_TRUE(love.ok()) << love.status();
  EXPECT_EQ(*love, "love");
}

TEST_F(MilestoneCommandTest, BadInvocationsNameWhatIsWrong) {
  const auto no_kind = RunTrainer("milestone save");
  EXPECT_EQ(no_kind.rc, 2);
  EXPECT_THAT(no_kind.output, HasSubstr("--kind"));
  const auto bad_name = RunTrainer(absl::StrCat(
      "milestone restore ", Flags("iq", "runs"), " --name hopper"));
  EXPECT_EQ(bad_name.rc, 2);
  EXPECT_THAT(bad_name.output, HasSubstr("<env>.vte"));
  const auto action = RunTrainer("milestone move");
  EXPECT_EQ(action.rc, 2);
  EXPECT_THAT(action.output, HasSubstr("unknown action"));
  const auto help = RunTrainer("milestone --help");
  EXPECT_EQ(help.rc, 0);
  EXPECT_THAT(help.output, HasSubstr("restore --kind"));
  EXPECT_THAT(help.output, Not(HasSubstr("unknown")));
}

}  // namespace
}  // namespace vte
