// The downstream heads' train / validation / test split (models/heads_split.h)
// of a dataset's embedding rows, rebuilt exactly as the heads were trained
// on it, so that evaluation scores the heads on their own test episodes and
// the OOD calibration fits on their training ones. Torch-free.
#ifndef VTE_EVAL_HEADS_ROWS_H_
#define VTE_EVAL_HEADS_ROWS_H_

#include <vector>

#include "absl/status/statusor.h"
#include "vte/bundle/dataset_embedding.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// Indices into the rows of a DatasetEmbeddings.
struct HeadsRows {
  std::vector<int> rows;  // every row the split cuts, in dataset order
  std::vector<int> train;
  std::vector<int> validation;
  std::vector<int> test;
  std::vector<int> demos;  // the held-out demonstrations (split 1)
};

// The heads' rows are the split-0 episodes with one of the manifest's levels,
// in dataset order, cut by SplitForHeads with the manifest's heads config;
// the other labelled episodes are demonstrations. InvalidArgument as
// SplitForHeads.
absl::StatusOr<HeadsRows> SplitEmbeddingRowsForHeads(
    const TrajectoryDataset& ds, const DatasetEmbeddings& emb,
    const vte::v1::ModelManifest& manifest);

}  // namespace vte

#endif  // VTE_EVAL_HEADS_ROWS_H_
