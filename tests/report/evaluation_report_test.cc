// The eval section's paper columns and regression reference come from the
// paper numbers file: the shipped one gives the sentence docs/results/<env>.md
// carries, and an environment with its own figures (Pusher) gets its own.
#include "vte/report/evaluation_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/test_util/scripted_dataset.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/report/paper_numbers.h"

namespace vte {
namespace {

using ::testing::HasSubstr;

class EvaluationReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto paper =
        ReadPaperNumbers(absl::StrCat(VTE_SOURCE_DIR, "/", kPaperNumbersPath));
    ASSERT_TRUE(paper.ok()) << paper.status();
    paper_ = *paper;
    auto bundle = LoadBundle(
        absl::StrCat(VTE_SOURCE_DIR, "/tests/testdata/models/tiny/1"));
    ASSERT_TRUE(bundle.ok()) << bundle.status();
    EvaluatedBundle e;
    e.name = "tiny";
    e.bundle = *std::move(bundle);
    e.eval.accuracy = 0.5;
    e.eval.level_mean_rel_error = 0.032;
    e.eval.spread_std = {1.0, 2.0};
    e.eval.spread_mean = {0.0, 0.1};
    all_.push_back(std::move(e));
    ds_ = testing::ScriptedHopperDataset({0.0, 0.5}, {"low", "high"}, 2, 1, 20);
  }

  std::string Section(const std::string& env_id) {
    return EvaluationSection(env_id, "vte-trainer eval", "data/x.h5", 7, all_,
                             "figures", ds_, paper_);
  }

  vte::v1::PaperNumbers paper_;
  std::vector<EvaluatedBundle> all_;
  TrajectoryDataset ds_;
};

TEST_F(EvaluationReportTest, TheRegressionReferenceIsComputedFromThePaper) {
  EXPECT_THAT(Section("Hopper-v4"),
              HasSubstr("gives 3.2 % relative error: the spread of this "
                        "dataset's level bands. For the paper's datasets "
                        "(docs/method.md section 2: mean and std per level, "
                        "E|x - mean| = 0.8 std for a normal) it is about 1.9 "
                        "/ 0.8 / 0.8 % for Hopper / Walker2d / HalfCheetah, "
                        "where the paper's regression errors (3.1 / 0.7 / 0.8 "
                        "%) sit.\n"));
}

TEST_F(EvaluationReportTest, PaperColumnsAreThoseOfTheEnvironment) {
  ASSERT_EQ(all_[0].bundle->manifest().encoder(),
            vte::v1::ModelManifest::VTE_MLP);
  EXPECT_THAT(Section("Hopper-v4"), HasSubstr("| 100.0 % | 0.0 % | 2.7 % |"));
  EXPECT_THAT(Section("Pusher-v4"), HasSubstr("| 97.6 % | 0.0 % | 2.4 % |"));
  // no figures for a custom task: dashes
  EXPECT_THAT(Section("custom/arm"), HasSubstr("| - | 0.0 % | - |"));
}

}  // namespace
}  // namespace vte
