#include "vte/report/ood_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "vte/plot/plot.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using vte::v1::OodCalibration;

// Fraction of `scores` above `threshold`.
double Above(const std::vector<float>& scores, double threshold) {
  if (scores.empty()) return 0;
  return static_cast<double>(
             std::count_if(scores.begin(), scores.end(),
                           [&](float s) { return s > threshold; })) /
         scores.size();
}

std::string HistogramFile(OodCalibration::Score score) {
  return absl::StrCat(
      "ood_", absl::AsciiStrToLower(OodCalibration::Score_Name(score)), ".svg");
}

// The candidate's histogram: the held-out episodes and each set, on a log10
// axis when every score is positive.
std::string CandidateHistogramSvg(const vte::v1::ModelManifest& m,
                                  const std::vector<OodSet>& sets,
                                  const OodCandidate& k) {
  std::vector<std::pair<std::string, const std::vector<float>*>> groups = {
      {"held-out in-distribution", &k.in_distribution}};
  for (const OodSet& s : sets)
    groups.push_back({s.name, &k.out_of_distribution.at(s.name)});
  bool positive = true;
  for (const auto& g : groups)
    for (float v : *g.second) positive &= v > 0;
  std::vector<Series> hist;
  for (const auto& [name, values] : groups) {
    Series s;
    s.name = name;
    for (float v : *values) s.y.push_back(positive ? std::log10(v) : v);
    hist.push_back(std::move(s));
  }
  ChartOptions opt;
  opt.title = absl::StrCat(m.env_id(), ": ", OodScoreTitle(k.score),
                           " of held-out and out-of-distribution episodes");
  opt.x_label = positive ? absl::StrCat("log10 ", OodScoreTitle(k.score))
                         : OodScoreTitle(k.score);
  opt.y_label = "episodes";
  return HistogramSvg(hist, 30, opt);
}

}  // namespace

std::string OodScoreTitle(OodCalibration::Score s) {
  switch (s) {
    case OodCalibration::MAHALANOBIS:
      return "Mahalanobis distance";
    case OodCalibration::PRIOR_KL:
      return "KL to the prior";
    case OodCalibration::ACTION_NLL:
      return "decoder action NLL";
    default:
      return "?";
  }
}

std::string OodReportMarkdown(const vte::v1::ModelManifest& m,
                              const std::vector<OodSet>& sets,
                              const OodEvaluation& ev,
                              const OodCalibration& calibration) {
  // the table
  std::string md = absl::StrFormat(
      "AUROC of separating %d held-out in-distribution %s episodes (the "
      "heads' test split and the held-out demonstrations) from each set "
      "(%s version %d; Mahalanobis fit on the heads' train split, %d "
      "episodes; thresholds from its validation split, %d episodes).\n\n",
      ev.in_distribution, m.env_id(), m.name(), m.version(), ev.train,
      ev.calibration);
  std::vector<std::string> header = {"score"};
  for (const OodSet& s : sets) header.push_back(s.name);
  header.push_back("mean");
  absl::StrAppend(&md, "| ", absl::StrJoin(header, " | "), " |\n|");
  for (size_t i = 0; i < header.size(); ++i) absl::StrAppend(&md, "---|");
  absl::StrAppend(&md, "\n");
  for (size_t c = 0; c < ev.candidates.size(); ++c) {
    const OodCandidate& k = ev.candidates[c];
    std::vector<std::string> row = {
        OodScoreTitle(k.score) +
        (static_cast<int>(c) == ev.best ? " (chosen)" : "")};
    for (const OodSet& s : sets)
      row.push_back(absl::StrFormat("%.3f", k.auroc.at(s.name)));
    row.push_back(absl::StrFormat("%.3f", k.mean_auroc));
    absl::StrAppend(&md, "| ", absl::StrJoin(row, " | "), " |\n");
  }
  // the sets and the chosen score's flag rates
  const OodCandidate& best = ev.candidates[ev.best];
  absl::StrAppend(&md, "\nSets: ",
                  absl::StrJoin(sets, "; ",
                                [](std::string* o, const OodSet& s) {
                                  absl::StrAppend(o, "`", s.name,
                                                  "` = ", s.description, " (",
                                                  s.episodes.num_episodes(),
                                                  " episodes)");
                                }),
                  ".\n\n");
  absl::StrAppendFormat(
      &md,
      "Chosen score: %s. Thresholds: p95 %.4g, p99 %.4g. Flagged beyond p95 / "
      "p99: held-out in-distribution %.1f %% / %.1f %%",
      OodScoreTitle(best.score), calibration.threshold_p95(),
      calibration.threshold_p99(),
      100 * Above(best.in_distribution, calibration.threshold_p95()),
      100 * Above(best.in_distribution, calibration.threshold_p99()));
  for (const OodSet& s : sets) {
    absl::StrAppendFormat(&md, "; %s %.1f %% / %.1f %%", s.name,
                          100 * Above(best.out_of_distribution.at(s.name),
                                      calibration.threshold_p95()),
                          100 * Above(best.out_of_distribution.at(s.name),
                                      calibration.threshold_p99()));
  }
  absl::StrAppend(&md, ".\n");
  absl::StrAppend(&md, "\n![", OodScoreTitle(best.score), " histogram](",
                  HistogramFile(best.score), ")\n");
  return md;
}

std::string OodScoresCsv(const std::vector<OodSet>& sets,
                         const OodEvaluation& ev) {
  std::string csv = "set,score_kind,score\n";
  for (const OodCandidate& k : ev.candidates) {
    const std::string kind = OodCalibration::Score_Name(k.score);
    for (float v : k.in_distribution) {
      absl::StrAppend(&csv, "in_distribution,", kind, ",", v, "\n");
    }
    for (float v : k.calibration) {
      absl::StrAppend(&csv, "calibration,", kind, ",", v, "\n");
    }
    for (const OodSet& s : sets) {
      for (float v : k.out_of_distribution.at(s.name))
        absl::StrAppend(&csv, s.name, ",", kind, ",", v, "\n");
    }
  }
  return csv;
}

absl::StatusOr<std::string> WriteOodReport(const std::string& out_dir,
                                           const vte::v1::ModelManifest& m,
                                           const std::vector<OodSet>& sets,
                                           const OodEvaluation& ev,
                                           const OodCalibration& calibration) {
  // a folder that cannot be made shows up as the first write's error
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  for (const OodCandidate& k : ev.candidates) {
    VTE_RETURN_IF_ERROR(WriteSvg(out_dir + "/" + HistogramFile(k.score),
                                 CandidateHistogramSvg(m, sets, k)));
  }
  VTE_RETURN_IF_ERROR(
      WriteFileAtomically(out_dir + "/ood_scores.csv", OodScoresCsv(sets, ev)));
  std::string md = OodReportMarkdown(m, sets, ev, calibration);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(out_dir + "/ood.md", md));
  return md;
}

}  // namespace vte
