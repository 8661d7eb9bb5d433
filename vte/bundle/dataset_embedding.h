// Embedding every episode of a trajectory dataset through a loaded bundle,
// in batches, as the server would (the conditioning tables, the search index
// and the evaluation all start from these embeddings). Torch-free.
// Thread safety: as the bundle's const methods.
#ifndef VTE_BUNDLE_DATASET_EMBEDDING_H_
#define VTE_BUNDLE_DATASET_EMBEDDING_H_

#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/serving/servable.h"

namespace vte {

// Posterior means (raw) of dataset episodes, row i for episodes[i].
struct DatasetEmbeddings {
  std::vector<int> episodes;
  int dim = 0;
  std::vector<float> mu;      // episodes.size() x dim
  std::vector<float> logvar;  // episodes.size() x dim
  double seconds = 0;         // wall time of the Embed calls
};

// Embeds every episode of `ds` in Bundle::Embed calls of `batch_size`
// trajectories; `progress(done, total)` after each call if set.
absl::StatusOr<DatasetEmbeddings> EmbedDataset(
    const Bundle& bundle, const TrajectoryDataset& ds, int batch_size,
    const std::function<void(int, int)>& progress = nullptr);

}  // namespace vte

#endif  // VTE_BUNDLE_DATASET_EMBEDDING_H_
