// Training and evaluating the downstream heads (docs/method.md section 5):
// Adam, mini-batches, a fixed number of epochs, and the parameters of the
// epoch with the lowest validation loss kept. The classifier minimises cross
// entropy and reports accuracy; the regressor predicts standardised returns
// and minimises (and reports) the relative error of the de-standardised
// prediction.
#ifndef VTE_MODELS_HEADS_TRAINING_H_
#define VTE_MODELS_HEADS_TRAINING_H_

#include <torch/torch.h>

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/dist/process_group.h"
#include "vte/models/heads.h"
#include "vte/models/vte_training.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

struct HeadTrainingResult {
  Head head{nullptr};  // eval mode, the best-validation parameters
  int best_epoch = 0;  // 1-based
  // per epoch: mean training loss, validation loss, validation metric
  // (accuracy or relative error)
  std::vector<double> train_loss, val_loss, val_metric;
  double best_val_loss = 0;
  double val_metric_at_best = 0;
  double test_metric = 0;  // accuracy or relative error on split.test
};

// x [N, dim] raw embeddings (the head z-scores them with split.train's
// statistics); labels in [0, num_classes). With a data-parallel `group`
// every rank passes the same inputs and trains on its shard of each
// mini-batch (vte/dist/data_parallel.h); all ranks return the same head.
absl::StatusOr<HeadTrainingResult> TrainClassifier(
    const torch::Tensor& x, absl::Span<const int> labels, int num_classes,
    const HeadsSplit& split, const vte::v1::HeadsConfig& config,
    ProcessGroup* group = nullptr);
// targets: the returns (standardised with split.train's mean/std inside).
absl::StatusOr<HeadTrainingResult> TrainRegressor(
    const torch::Tensor& x, absl::Span<const double> targets,
    const HeadsSplit& split, const vte::v1::HeadsConfig& config,
    ProcessGroup* group = nullptr);

struct HeadsReport {
  HeadsSplit split;       // indices into the rows used (see RunHeads)
  std::vector<int> rows;  // table rows used: split 0 with a level
  HeadTrainingResult classifier;
  HeadTrainingResult regressor;
  EmbeddingSpread spread;  // of the embeddings of `rows` (collapse check)
  double accuracy = 0;     // test split
  double regression_rel_error = 0;  // test split
};

// Both heads on the table's split-0 rows with a known level. With a
// non-empty out_dir, writes there: classifier.pt, regressor.pt, heads.csv
// (per epoch), heads_curves.svg, and heads.pbtxt (a ModelManifest holding
// the heads config, return_mean/std, embedding_dim, level_names, files and
// metrics: accuracy, regression_rel_error, their validation values, and
// embedding_spread_{mean,min,max}_std).
// With a `group`, rank 0 alone writes out_dir.
absl::StatusOr<HeadsReport> RunHeads(
    const EmbeddingTable& table, const std::vector<std::string>& level_names,
    const vte::v1::HeadsConfig& config, const std::string& out_dir,
    const std::string& title, ProcessGroup* group = nullptr);

}  // namespace vte

#endif  // VTE_MODELS_HEADS_TRAINING_H_
