// Additions to a published bundle: the similar-trajectory search index of a
// dataset (`vte-trainer index`) and the out-of-distribution calibration
// (`vte-trainer ood-eval --calibrate`). A published version is never
// modified: each addition publishes version N+1 of the same model through
// ExportBundle (the version's files plus the addition, checked by loading it
// before the rename), so a polling server picks it up as a new version and
// the version it serves stays byte-identical. Errors leave the model's
// folder as it was.
#ifndef VTE_BUNDLE_EXPORT_SEARCH_INDEX_EXPORT_H_
#define VTE_BUNDLE_EXPORT_SEARCH_INDEX_EXPORT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "vte/search/neighbor_search.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// Below this many entries a bundle's index searches exactly: bench/search_bench
// measures where exact and HNSW search cross (docs/search_ood_streaming.md).
inline constexpr int64_t kDefaultExactBelow = 5000;

struct SearchIndexOptions {
  int batch_size = 64;  // trajectories per Embed call
  int64_t exact_below = kDefaultExactBelow;
  HnswOptions hnsw;
};

// A version published from another: models_root/name/<version>.
struct PublishedVersion {
  int64_t version = 0;
  std::string dir;
};

struct SearchIndexPublished {
  PublishedVersion published;
  vte::v1::SearchIndexInfo info;
};

// Embeds every episode of `dataset_path` with the bundle at `version_dir`
// (models_root/name/N) and publishes version N' = (largest version) + 1 with
// the index as search_index.bin, recorded in manifest.search_index.
absl::StatusOr<SearchIndexPublished> AddSearchIndex(
    const std::string& version_dir, const std::string& dataset_path,
    const SearchIndexOptions& options);

// Publishes the next version of the bundle at `version_dir` with
// manifest.ood set to `calibration`.
absl::StatusOr<PublishedVersion> SetOodCalibration(
    const std::string& version_dir, const vte::v1::OodCalibration& calibration);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_SEARCH_INDEX_EXPORT_H_
