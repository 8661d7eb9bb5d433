// The OOD report of a hand-made evaluation: the AUROC table marks the chosen
// score, the flag rates follow from the thresholds, the CSV lists every
// scored episode, and WriteOodReport writes one histogram per candidate.
#include "vte/report/ood_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "vte/util/file_util.h"

namespace vte {
namespace {

using ::testing::HasSubstr;
using vte::v1::OodCalibration;

struct Fixture {
  vte::v1::ModelManifest manifest;
  std::vector<OodSet> sets;
  OodEvaluation evaluation;
  OodCalibration calibration;
};

// Two candidates on one set of two episodes; the second is chosen.
Fixture MakeFixture() {
  Fixture f;
  f.manifest.set_env_id("Hopper-v4");
  f.manifest.set_name("hopper");
  f.manifest.set_version(3);
  OodSet set;
  set.name = "random_policy";
  set.description = "uniform random actions";
  set.episodes.episodes.resize(2);
  f.sets.push_back(std::move(set));
  OodEvaluation& ev = f.evaluation;
  ev.train = 20;
  ev.calibration = 5;
  ev.in_distribution = 4;
  OodCandidate kl;
  kl.score = OodCalibration::PRIOR_KL;
  kl.calibration = {1.0f};
  kl.in_distribution = {1, 2, 3, 4};
  kl.out_of_distribution["random_policy"] = {2, 3};
  kl.auroc["random_policy"] = 0.5;
  kl.mean_auroc = 0.5;
  OodCandidate maha;
  maha.score = OodCalibration::MAHALANOBIS;
  maha.calibration = {1.5f, 2.5f};
  maha.in_distribution = {1, 2, 3, 10};
  maha.out_of_distribution["random_policy"] = {20, 30};
  maha.auroc["random_policy"] = 0.9375;
  maha.mean_auroc = 0.9375;
  ev.candidates = {kl, maha};
  ev.best = 1;
  f.calibration.set_threshold_p95(2.5);
  f.calibration.set_threshold_p99(25);
  return f;
}

TEST(OodReportTest, TheTableMarksTheChosenScoreAndTheFlagRatesFollow) {
  const Fixture f = MakeFixture();
  const std::string md =
      OodReportMarkdown(f.manifest, f.sets, f.evaluation, f.calibration);
  EXPECT_THAT(md, HasSubstr("AUROC of separating 4 held-out in-distribution "
                            "Hopper-v4 episodes"));
  EXPECT_THAT(md, HasSubstr("(hopper version 3; Mahalanobis fit on the "
                            "heads' train split, 20 episodes; thresholds "
                            "from its validation split, 5 episodes)"));
  EXPECT_THAT(md, HasSubstr("| score | random_policy | mean |\n|---|---|---|"));
  EXPECT_THAT(md, HasSubstr("| KL to the prior | 0.500 | 0.500 |\n"));
  EXPECT_THAT(md, HasSubstr("| Mahalanobis distance (chosen) | 0.938 | "
                            "0.938 |\n"));
  EXPECT_THAT(md, HasSubstr("Sets: `random_policy` = uniform random actions "
                            "(2 episodes).\n"));
  // beyond p95 2.5: 2 of 4 held-out, both OOD; beyond p99 25: 0 and 1 of 2
  EXPECT_THAT(md, HasSubstr("Chosen score: Mahalanobis distance. Thresholds: "
                            "p95 2.5, p99 25. Flagged beyond p95 / p99: "
                            "held-out in-distribution 50.0 % / 0.0 %; "
                            "random_policy 100.0 % / 50.0 %.\n"));
  EXPECT_THAT(md, HasSubstr("![Mahalanobis distance histogram]"
                            "(ood_mahalanobis.svg)\n"));
}

TEST(OodReportTest, TheCsvListsEveryScoredEpisode) {
  const Fixture f = MakeFixture();
  const std::string csv = OodScoresCsv(f.sets, f.evaluation);
  EXPECT_EQ(csv,
            "set,score_kind,score\n"
            "in_distribution,PRIOR_KL,1\nin_distribution,PRIOR_KL,2\n"
            "in_distribution,PRIOR_KL,3\nin_distribution,PRIOR_KL,4\n"
            "calibration,PRIOR_KL,1\n"
            "random_policy,PRIOR_KL,2\nrandom_policy,PRIOR_KL,3\n"
            "in_distribution,MAHALANOBIS,1\nin_distribution,MAHALANOBIS,2\n"
            "in_distribution,MAHALANOBIS,3\nin_distribution,MAHALANOBIS,10\n"
            "calibration,MAHALANOBIS,1.5\ncalibration,MAHALANOBIS,2.5\n"
            "random_policy,MAHALANOBIS,20\nrandom_policy,MAHALANOBIS,30\n");
}

TEST(OodReportTest, WritesTheMarkdownTheCsvAndAHistogramPerCandidate) {
  const Fixture f = MakeFixture();
  const std::string dir = ::testing::TempDir() + "/ood_report_" +
                          std::to_string(::getpid()) + "/out";
  std::filesystem::remove_all(dir);
  auto md =
      WriteOodReport(dir, f.manifest, f.sets, f.evaluation, f.calibration);
  ASSERT_TRUE(md.ok()) << md.status();
  EXPECT_EQ(*md,
            OodReportMarkdown(f.manifest, f.sets, f.evaluation, f.calibration));
  for (const char* file : {"ood.md", "ood_scores.csv", "ood_prior_kl.svg",
                           "ood_mahalanobis.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + file)) << file;
  }
  auto written = ReadFile(dir + "/ood.md");
  ASSERT_TRUE(written.ok()) << written.status();
  EXPECT_EQ(*written, *md);
  auto svg = ReadFile(dir + "/ood_mahalanobis.svg");
  ASSERT_TRUE(svg.ok()) << svg.status();
  EXPECT_THAT(*svg, HasSubstr("log10 Mahalanobis distance"));
  std::filesystem::remove_all(std::filesystem::path(dir).parent_path());
}

}  // namespace
}  // namespace vte
