// The results-report section and the figures of `vte-trainer eval`: an
// environment's bundles (VTE and the baselines) evaluated on its dataset
// through the served Bundle interface (vte/eval/bundle_evaluation.h), beside
// the paper's numbers (docs/method.md section 7).
#ifndef VTE_REPORT_EVALUATION_REPORT_H_
#define VTE_REPORT_EVALUATION_REPORT_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/serving/servable.h"
#include "vte/v1/paper_numbers.pb.h"

namespace vte {

// One evaluated bundle.
struct EvaluatedBundle {
  std::string name;  // model name; the prefix of its figures' files
  std::string dir;   // its version folder
  std::unique_ptr<Bundle> bundle;
  DatasetEmbeddings embeddings;  // of the whole dataset
  BundleEvaluation eval;
};

// The newest version of model `name` in the first of `roots` that has one,
// loaded, with the whole dataset embedded through it (Embed calls of
// `batch_size` trajectories, a progress line on stderr) and evaluated with
// `options`. NotFound when no root has a version of `name`; InvalidArgument
// when the bundle is for another task than the dataset; errors of loading
// and embedding are prefixed with the version folder.
absl::StatusOr<EvaluatedBundle> EvaluateLatestBundle(
    const std::vector<std::string>& roots, const std::string& name,
    const TrajectoryDataset& ds, int batch_size,
    const EvaluationOptions& options);

// Writes <figures>/<name>_tsne.svg (when the evaluation has a t-SNE),
// <name>_pca.svg and <name>_wasserstein.svg; the folder must exist. Errors:
// a file cannot be written.
absl::Status WriteEvaluationFigures(const EvaluatedBundle& bundle,
                                    const TrajectoryDataset& ds,
                                    const std::string& figures);

// The markdown section of environment `env_id` (non-empty `all`): the
// accuracy and regression table against the paper, the collapse check, the
// W2 tables, links to the figures under `figures_rel` (relative to the
// report) and the wall times. `command`, `dataset_path` and its digest are
// stated as the section's source; the paper's figures come from
// `paper_numbers` (configs/paper_numbers.pbtxt).
std::string EvaluationSection(
    const std::string& env_id, const std::string& command,
    const std::string& dataset_path, uint64_t dataset_digest,
    const std::vector<EvaluatedBundle>& all, const std::string& figures_rel,
    const TrajectoryDataset& ds, const vte::v1::PaperNumbers& paper_numbers);

// The names `vte-trainer eval` evaluates by default for a task's short
// name: <env>, <env>-vte-mlp, <env>-skill-pooling, <env>-gcpc, <env>-gcpc-nr.
std::vector<std::string> DefaultEvaluationNames(const std::string& short_name);

struct EvaluationReportOptions {
  std::string env_id;  // canonical; the dataset must be of it
  std::string dataset_path;
  std::vector<std::string> roots;  // model repository first, then baselines
  std::vector<std::string> names;  // a name no root has is skipped (stderr)
  std::string report;   // markdown file whose "eval <short>" section goes
  std::string figures;  // SVG folder, created if missing
  std::string command;  // the section's stated source
  int batch_size = 32;  // trajectories per Embed call
  EvaluationOptions evaluation;
};

// Evaluates every named bundle (EvaluateLatestBundle), writes its figures
// and replaces the report's section. `on_bundle` sees each bundle when it is
// evaluated. InvalidArgument if no name has a version or the dataset is of
// another task; the first evaluation or write error otherwise.
absl::StatusOr<std::vector<EvaluatedBundle>> WriteEvaluationReport(
    const EvaluationReportOptions& o, const TrajectoryDataset& ds,
    const vte::v1::PaperNumbers& paper_numbers,
    const std::function<void(const EvaluatedBundle&)>& on_bundle);

}  // namespace vte

#endif  // VTE_REPORT_EVALUATION_REPORT_H_
