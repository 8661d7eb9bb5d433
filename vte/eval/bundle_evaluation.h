// Evaluation of an exported bundle on its dataset, through the same Bundle
// interface the server answers with (so the report measures what is served,
// not what the trainer held in memory): classification accuracy and relative
// return error on the heads' test split (re-derived from the manifest's heads
// config) and on the held-out demonstrations, the embedding spread (the
// skill-pooling collapse check), Wasserstein distances between sets of
// embeddings per level, and 2-D t-SNE / PCA maps. Torch-free.
#ifndef VTE_EVAL_BUNDLE_EVALUATION_H_
#define VTE_EVAL_BUNDLE_EVALUATION_H_

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/serving/servable.h"

namespace vte {

struct EvaluationOptions {
  double tsne_perplexity = 3;  // the paper's setting
  uint64_t seed = 1;           // t-SNE initialisation, set sampling
  int set_size = 10;           // embeddings per set (Wasserstein)
};

struct BundleEvaluation {
  // Heads' test split of the training episodes (split 0, level known).
  int test_trajectories = 0;
  double accuracy = 0;
  double regression_rel_error = 0;
  // Reference for the regression error, independent of the embedding: the
  // relative error of answering each test episode with the mean training
  // return of its true level. Sets the scale of regression_rel_error: the
  // wider a dataset's level bands, the larger it is.
  double level_mean_rel_error = 0;
  // The held-out demonstrations (split 1); count 0 if the dataset has none.
  int demo_trajectories = 0;
  double demo_accuracy = 0;
  double demo_regression_rel_error = 0;
  // Per-dimension standard deviation and mean of the raw embeddings of the
  // training episodes (split 0).
  std::vector<double> spread_std;
  std::vector<double> spread_mean;
  // W2 between sets of `set_size` embeddings (z-scored with the manifest's
  // embedding statistics when it has them): rows = held-out demonstrations
  // of each level, columns = test-split episodes of each level; NaN where a
  // level has too few. Diagonal small and off-diagonal large = the levels
  // separate.
  std::vector<std::vector<double>> wasserstein;
  // 2-D maps of the test split and the demonstrations (t-SNE) and of all
  // split-0 episodes (PCA), with each point's level.
  std::vector<std::array<double, 2>> tsne;
  std::vector<int> tsne_levels;
  std::vector<std::array<double, 2>> pca;
  std::vector<int> pca_levels;
  std::vector<double> pca_explained;  // variance ratio of the two components
};

absl::StatusOr<BundleEvaluation> EvaluateBundle(
    const Bundle& bundle, const TrajectoryDataset& ds,
    const DatasetEmbeddings& embeddings, const EvaluationOptions& options);

}  // namespace vte

#endif  // VTE_EVAL_BUNDLE_EVALUATION_H_
