#include "vte/eval/heads_rows.h"

#include "vte/models/heads_split.h"
#include "vte/util/status_macros.h"

namespace vte {

absl::StatusOr<HeadsRows> SplitEmbeddingRowsForHeads(
    const TrajectoryDataset& ds, const DatasetEmbeddings& emb,
    const vte::v1::ModelManifest& manifest) {
  HeadsRows out;
  std::vector<int>& rows = out.rows;
  std::vector<int> row_levels;
  for (size_t r = 0; r < emb.episodes.size(); ++r) {
    const EpisodeInfo& e = ds.episodes[emb.episodes[r]];
    if (e.level < 0 || e.level >= manifest.level_names_size()) continue;
    if (e.split == 0) {
      rows.push_back(static_cast<int>(r));
      row_levels.push_back(e.level);
    } else {
      out.demos.push_back(static_cast<int>(r));
    }
  }
  VTE_ASSIGN_OR_RETURN(HeadsSplit split,
                       SplitForHeads(row_levels, manifest.heads()));
  for (int i : split.train) out.train.push_back(rows[i]);
  for (int i : split.validation) out.validation.push_back(rows[i]);
  for (int i : split.test) out.test.push_back(rows[i]);
  return out;
}

}  // namespace vte
