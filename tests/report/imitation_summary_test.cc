// The imitation summary reads <env>.<method> record folders as
// imitation-eval writes them and tabulates the error and the per-level
// returns beside the paper's numbers; a folder that does not follow the
// naming is refused by name.
#include "vte/report/imitation_summary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "vte/report/paper_numbers.h"
#include "vte/util/csv_writer.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The project's copy of the paper's figures.
const vte::v1::PaperNumbers& Paper() {
  static const vte::v1::PaperNumbers* paper = [] {
    auto read =
        ReadPaperNumbers(std::string(VTE_SOURCE_DIR) + "/" + kPaperNumbersPath);
    EXPECT_TRUE(read.ok()) << read.status();
    return new vte::v1::PaperNumbers(read.ok() ? *read
                                               : vte::v1::PaperNumbers());
  }();
  return *paper;
}

// One record: per level two episodes with the given errors.
void WriteRecord(const std::string& dir, const std::vector<double>& errors) {
  fs::create_directories(dir);
  auto csv = CsvWriter::Open(dir + "/imitation.csv",
                             {"demo_episode", "level", "demo_return", "seed",
                              "return", "length", "error"});
  ASSERT_TRUE(csv.ok());
  for (size_t i = 0; i < errors.size(); ++i) {
    const int level = static_cast<int>(i / 2);
    const double demo = 1000.0 * (level + 1);
    ASSERT_TRUE(
        (*csv)
            ->Append({static_cast<double>(i), double(level), demo, double(i),
                      demo * (1 - errors[i]), 1000, errors[i]})
            .ok());
  }
}

std::string TempRoot(const std::string& name) {
  const std::string root =
      ::testing::TempDir() + "/" + name + "_" + std::to_string(::getpid());
  fs::remove_all(root);
  return root;
}

TEST(ImitationSummaryTest, TabulatesErrorsAndReturnsBesideThePaper) {
  const std::string root = TempRoot("imitation_summary");
  WriteRecord(root + "/hopper.vte-bc", {0.1, 0.3, 0.1, 0.3, 0.1, 0.3});
  WriteRecord(root + "/walker2d.vte-bc", {0, 0, 0, 0, 0, 0});
  WriteRecord(root + "/hopper.known-abl-bc", {0.5, 0.5, 0.5, 0.5, 0.5, 0.5});
  auto records = ReadImitationRecords(root);
  ASSERT_TRUE(records.ok()) << records.status();
  ASSERT_EQ(records->size(), 3u);
  EXPECT_EQ((*records)[0].method, "known-abl-bc");
  EXPECT_EQ((*records)[1].env, "hopper");
  EXPECT_EQ((*records)[2].env, "walker2d");

  const std::string md = ImitationSummaryMarkdown(*records, Paper());
  // mean 20 %, std 10 %; the paper's VTE row for Hopper and Walker2d
  EXPECT_THAT(md, HasSubstr("| vte | behaviour cloning | 20.0 +- 10.0 | "
                            "0.9 +- 2.8 | 0.0 +- 0.0 | 13.1 +- 20.3 | | "
                            "1.5 +- 1.2 |"));
  EXPECT_THAT(md, HasSubstr("| known-abl | behaviour cloning | 50.0 +- 0.0 | "
                            "9.2 +- 16.7 |"));
  // returns per level: low demos 1000, achieved 900 and 700
  EXPECT_THAT(md, HasSubstr("| Hopper | demonstrations | - | 1000 | 2000 | "
                            "3000 |"));
  EXPECT_THAT(md, HasSubstr("| Hopper | vte | behaviour cloning | 800 +- 100 "
                            "| 1600 +- 200 | 2400 +- 300 |"));
  fs::remove_all(root);
}

TEST(ImitationSummaryTest, OrdersTheLearnersOfAConditioningServedFirst) {
  const std::string root = TempRoot("imitation_summary_learners");
  WriteRecord(root + "/hopper.vte-iq", {0.4, 0.4, 0.4, 0.4, 0.4, 0.4});
  WriteRecord(root + "/hopper.vte-bc100k", {0.2, 0.2, 0.2, 0.2, 0.2, 0.2});
  WriteRecord(root + "/hopper.vte-bc", {0.3, 0.3, 0.3, 0.3, 0.3, 0.3});
  WriteRecord(root + "/hopper.vte-bcsel", {0.1, 0.1, 0.1, 0.1, 0.1, 0.1});
  auto records = ReadImitationRecords(root);
  ASSERT_TRUE(records.ok()) << records.status();
  const std::string md = ImitationSummaryMarkdown(*records, Paper());
  const size_t bc = md.find("| vte | behaviour cloning | 30.0");
  const size_t bcsel =
      md.find("| vte | behaviour cloning, selected on validation demos | 10.0");
  const size_t bc100k = md.find("| vte | behaviour cloning, 100k steps | 20.0");
  const size_t iq = md.find("| vte | conditional IQ-Learn | 40.0");
  ASSERT_NE(bc, std::string::npos) << md;
  ASSERT_NE(bcsel, std::string::npos) << md;
  ASSERT_NE(bc100k, std::string::npos) << md;
  ASSERT_NE(iq, std::string::npos) << md;
  EXPECT_LT(bc, bcsel);
  EXPECT_LT(bcsel, bc100k);
  EXPECT_LT(bc100k, iq);
  fs::remove_all(root);
}

// A training log as iq-learn's eval.csv has it (the columns read here).
void WriteTrainingLog(const std::string& dir,
                      const std::vector<std::vector<double>>& rows) {
  auto csv =
      CsvWriter::Open(dir + "/training_eval.csv",
                      {"step", "wall_seconds", "error_mean", "update_cpu_ms"});
  ASSERT_TRUE(csv.ok());
  for (const auto& row : rows) ASSERT_TRUE((*csv)->Append(row).ok());
}

TEST(ImitationSummaryTest, TabulatesTheTrainingCostOfRunsThatLoggedIt) {
  const std::string root = TempRoot("imitation_summary_cost");
  WriteRecord(root + "/walker2d.vte-iq", {0.1, 0.1, 0.1, 0.1, 0.1, 0.1});
  // the first window timed no update (before learning starts): not averaged
  WriteTrainingLog(root + "/walker2d.vte-iq", {{500000, 3600, 0.5, 0},
                                               {1000000, 7200, 0.2, 5},
                                               {1500000, 9000, 0.1, 6}});
  WriteRecord(root + "/walker2d.vte-bc", {0.2, 0.2, 0.2, 0.2, 0.2, 0.2});
  auto records = ReadImitationRecords(root);
  ASSERT_TRUE(records.ok()) << records.status();
  const std::string md = ImitationSummaryMarkdown(*records, Paper());
  // the last row's step and wall time; 1.5M / 9000 s; (5 + 6) / 2 ms
  EXPECT_THAT(md, HasSubstr("| Walker2d | vte | conditional IQ-Learn | 1500k "
                            "| 2.5 h | 167 | 5.5 ms | 10.0 +- 0.0 |"));
  // the cloned policy logged no training: no cost row
  EXPECT_THAT(md, ::testing::Not(HasSubstr("| Walker2d | vte | behaviour "
                                           "cloning | 1")));
  fs::remove_all(root);
}

TEST(ImitationSummaryTest, RefusesATrainingLogWithoutItsColumns) {
  const std::string root = TempRoot("imitation_summary_bad_log");
  WriteRecord(root + "/hopper.vte-iq", {0.1, 0.1});
  auto csv = CsvWriter::Open(root + "/hopper.vte-iq/training_eval.csv",
                             {"step", "error_mean"});
  ASSERT_TRUE(csv.ok());
  ASSERT_TRUE((*csv)->Append({1000, 0.5}).ok());
  csv->reset();
  auto records = ReadImitationRecords(root);
  EXPECT_EQ(records.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(records.status().message(), HasSubstr("training_eval.csv"));
  fs::remove_all(root);
}

TEST(ImitationSummaryTest, ATaskWithARecordButNoPaperFigureGetsAColumn) {
  const std::string root = TempRoot("imitation_summary_pusher");
  WriteRecord(root + "/hopper.vte-bc", {0.1, 0.3, 0.1, 0.3, 0.1, 0.3});
  WriteRecord(root + "/pusher.vte-bc", {0.2, 0.2, 0.2, 0.2, 0.2, 0.2});
  auto records = ReadImitationRecords(root);
  ASSERT_TRUE(records.ok()) << records.status();
  const std::string md = ImitationSummaryMarkdown(*records, Paper());
  // the paper's three imitation tasks, then Pusher (no paper figure: -);
  // HumanoidStandup has neither and no column
  EXPECT_THAT(md, HasSubstr("| conditioning | learner | Hopper | paper | "
                            "Walker2d | paper | HalfCheetah | paper | Pusher "
                            "| paper |\n|---|---|---|---|---|---|---|---|---|"
                            "---|\n"));
  EXPECT_THAT(md, HasSubstr("| 1.5 +- 1.2 | 20.0 +- 0.0 | - |\n"));
  EXPECT_THAT(md, HasSubstr("| Pusher | demonstrations | - |"));
  fs::remove_all(root);
}

TEST(ImitationSummaryTest, RefusesAFolderNotNamedEnvDotMethod) {
  const std::string root = TempRoot("imitation_summary_bad");
  WriteRecord(root + "/pong.vte-bc", {0.1, 0.1});
  auto records = ReadImitationRecords(root);
  EXPECT_EQ(records.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(records.status().message(), HasSubstr("pong.vte-bc"));
  EXPECT_THAT(records.status().message(), HasSubstr("humanoidstandup"));
  fs::remove_all(root);
}

}  // namespace
}  // namespace vte
