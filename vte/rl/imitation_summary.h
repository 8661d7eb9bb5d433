// The imitation tables of docs/results.md, generated from the recorded
// imitation-eval runs. A record is a folder <env>.<method> (e.g.
// docs/imitation_runs/hopper.vte-bc) holding the imitation.csv that
// `vte-trainer imitation-eval --out` wrote; <method> names the
// conditioning and the learner: vte-bc (the served policy), vte-decoder,
// vte-iq, known-abl-bc, gcpc-bc, skill-pooling-bc, ...
//
// Two tables: the imitation error (mean +- std over all episodes) per
// method and environment beside the paper's number for that conditioning,
// and the achieved return per level (the paper's Walker2d ablation reports
// skill pooling against VTE this way).
#ifndef VTE_RL_IMITATION_SUMMARY_H_
#define VTE_RL_IMITATION_SUMMARY_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct ImitationRecord {
  std::string env;     // hopper, walker2d, halfcheetah
  std::string method;  // e.g. vte-bc
  // one entry per episode, from imitation.csv
  std::vector<int> level;
  std::vector<double> demo_return, ret, error;
};

// Every <dir>/<env>.<method>/imitation.csv, sorted by method then env.
// InvalidArgument names a folder whose name or CSV does not parse.
absl::StatusOr<std::vector<ImitationRecord>> ReadImitationRecords(
    const std::string& dir);

// The two markdown tables (with a line saying where they come from).
std::string ImitationSummaryMarkdown(
    const std::vector<ImitationRecord>& records);

}  // namespace vte

#endif  // VTE_RL_IMITATION_SUMMARY_H_
