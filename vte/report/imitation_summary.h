// The imitation tables of docs/results.md, generated from the recorded
// imitation-eval runs. A record is a folder <env>.<method> (e.g.
// docs/imitation_runs/hopper.vte-bc) holding the imitation.csv that
// `vte-trainer imitation-eval --out` wrote; <method> names the
// conditioning and the learner: vte-bc (the served policy), vte-decoder,
// vte-iq, known-abl-bc, gcpc-bc, skill-pooling-bc, ...
//
// Three tables: the imitation error (mean +- std over all episodes) per
// method and environment beside the paper's number for that conditioning,
// the achieved return per level (the paper's Walker2d ablation reports
// skill pooling against VTE this way), and the training cost of the
// records that carry a training_eval.csv.
#ifndef VTE_REPORT_IMITATION_SUMMARY_H_
#define VTE_REPORT_IMITATION_SUMMARY_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/v1/paper_numbers.pb.h"

namespace vte {

struct ImitationRecord {
  std::string env;     // hopper, walker2d, halfcheetah
  std::string method;  // e.g. vte-bc
  // one entry per episode, from imitation.csv
  std::vector<int> level;
  std::vector<double> demo_return, ret, error;
  // From the training_eval.csv beside it, when the learner logged one
  // (IQ-Learn runs): the last evaluation's step and wall time (summed over
  // every resumption of a run) and the mean CPU time of one update
  // over the evaluation windows that timed any.
  struct TrainingCost {
    int64_t steps = 0;
    double wall_seconds = 0;
    double update_cpu_ms = 0;
  };
  std::optional<TrainingCost> training;
};

// Every <dir>/<env>.<method>/imitation.csv (and training_eval.csv when
// present), sorted by method then env. InvalidArgument names a folder whose
// name or CSV does not parse.
absl::StatusOr<std::vector<ImitationRecord>> ReadImitationRecords(
    const std::string& dir);

// The markdown tables (with a line saying where they come from), the
// paper's figures (configs/paper_numbers.pbtxt) beside ours.
std::string ImitationSummaryMarkdown(
    const std::vector<ImitationRecord>& records,
    const vte::v1::PaperNumbers& paper_numbers);

}  // namespace vte

#endif  // VTE_REPORT_IMITATION_SUMMARY_H_
