// The results-report section and the figures of `vte-trainer eval`: an
// environment's bundles (VTE and the baselines) evaluated on its dataset
// through the served Bundle interface (vte/eval/bundle_evaluation.h), beside
// the paper's numbers (docs/method.md section 7).
#ifndef VTE_REPORT_EVALUATION_REPORT_H_
#define VTE_REPORT_EVALUATION_REPORT_H_

#include <cstdint>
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

}  // namespace vte

#endif  // VTE_REPORT_EVALUATION_REPORT_H_
