// The report of an out-of-distribution evaluation (vte/eval/ood_evaluation.h)
// as `vte-trainer ood-eval --out DIR` writes it:
//   ood.md           the AUROC of every candidate score against every set,
//                    the sets, the chosen score's thresholds and the share of
//                    each set it flags, and the chosen score's histogram
//   ood_scores.csv   set,score_kind,score: every scored episode
//   ood_<kind>.svg   per candidate, the histogram of its scores (log10 when
//                    all are positive) of the held-out and the OOD episodes
#ifndef VTE_REPORT_OOD_REPORT_H_
#define VTE_REPORT_OOD_REPORT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/eval/ood_evaluation.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// "Mahalanobis distance", "KL to the prior", "decoder action NLL".
std::string OodScoreTitle(vte::v1::OodCalibration::Score score);

// The text of ood.md for `evaluation` of the bundle with `manifest` on
// `sets`, with `calibration` the chosen candidate's (CalibrationFor).
std::string OodReportMarkdown(const vte::v1::ModelManifest& manifest,
                              const std::vector<OodSet>& sets,
                              const OodEvaluation& evaluation,
                              const vte::v1::OodCalibration& calibration);

// The text of ood_scores.csv.
std::string OodScoresCsv(const std::vector<OodSet>& sets,
                         const OodEvaluation& evaluation);

// Writes the histograms, ood_scores.csv and ood.md into `out_dir` (created
// if missing), each file atomically; returns the text of ood.md. Errors:
// a file cannot be written.
absl::StatusOr<std::string> WriteOodReport(
    const std::string& out_dir, const vte::v1::ModelManifest& manifest,
    const std::vector<OodSet>& sets, const OodEvaluation& evaluation,
    const vte::v1::OodCalibration& calibration);

}  // namespace vte

#endif  // VTE_REPORT_OOD_REPORT_H_
