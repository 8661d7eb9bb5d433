#include "vte/bundle/dataset_embedding.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "vte/util/status_macros.h"

namespace vte {

absl::StatusOr<DatasetEmbeddings> EmbedDataset(
    const Bundle& bundle, const TrajectoryDataset& ds, int batch_size,
    const std::function<void(int, int)>& progress) {
  const auto& m = bundle.manifest();
  if (m.obs_dim() != ds.attrs.obs_dim || m.act_dim() != ds.attrs.act_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "bundle ", m.name(), "/", m.version(), " is for obs_dim ", m.obs_dim(),
        ", act_dim ", m.act_dim(), "; the dataset has ", ds.attrs.obs_dim, ", ",
        ds.attrs.act_dim));
  }
  if (batch_size <= 0) return absl::InvalidArgumentError("batch_size <= 0");
  DatasetEmbeddings out;
  out.dim = m.embedding_dim();
  const int n = ds.num_episodes();
  out.mu.reserve(static_cast<size_t>(n) * out.dim);
  out.logvar.reserve(static_cast<size_t>(n) * out.dim);
  const absl::Time start = absl::Now();
  std::vector<TrajectoryInput> batch;
  std::vector<float> mu, logvar;
  for (int first = 0; first < n; first += batch_size) {
    batch.clear();
    const int last = std::min(n, first + batch_size);
    for (int i = first; i < last; ++i) {
      batch.push_back({ds.EpisodeObservations(i), ds.EpisodeActions(i),
                       ds.episodes[i].length, ds.EpisodeRewards(i)});
      out.episodes.push_back(i);
    }
    VTE_RETURN_IF_ERROR(bundle.Embed(batch, &mu, &logvar));
    out.mu.insert(out.mu.end(), mu.begin(), mu.end());
    out.logvar.insert(out.logvar.end(), logvar.begin(), logvar.end());
    if (progress) progress(last, n);
  }
  out.seconds = absl::ToDoubleSeconds(absl::Now() - start);
  return out;
}

}  // namespace vte
