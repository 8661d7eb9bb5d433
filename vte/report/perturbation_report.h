// The figures of the perturbation study (vte/eval/perturbation_study.h): per
// metric, the change against each level's unshifted conditioning, by
// embedding dimension, one line per (level, shift).
#ifndef VTE_REPORT_PERTURBATION_REPORT_H_
#define VTE_REPORT_PERTURBATION_REPORT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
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

}  // namespace vte

#endif  // VTE_REPORT_PERTURBATION_REPORT_H_
