// The figures of the perturbation study (vte/eval/perturbation_study.h): per
// metric, the change against each level's unshifted conditioning, by
// embedding dimension, one line per (level, shift).
#ifndef VTE_REPORT_PERTURBATION_REPORT_H_
#define VTE_REPORT_PERTURBATION_REPORT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/eval/perturbation_study.h"

namespace vte {

// Writes <out_dir>/perturbation_return.svg, perturbation_speed.svg and
// perturbation_pitch.svg for `result` of environment `env_id`, run at
// `shifts`. Errors: a file cannot be written.
absl::Status WritePerturbationPlots(const std::string& out_dir,
                                    const std::string& env_id,
                                    const PerturbationResult& result,
                                    const std::vector<std::string>& levels,
                                    const std::vector<double>& shifts);

// Writes perturbation.csv, perturbation.md (the table under `heading`) and
// the plots into `out_dir` (created) and returns the table. Errors: a file
// cannot be written.
absl::StatusOr<std::string> WritePerturbationReport(
    const std::string& out_dir, const std::string& env_id,
    const PerturbationResult& result, const std::vector<std::string>& levels,
    const std::vector<double>& shifts, const std::string& heading);

}  // namespace vte

#endif  // VTE_REPORT_PERTURBATION_REPORT_H_
