// Additions to an exported bundle version, in place: the similar-trajectory
// search index of a dataset (`vte-trainer index`) and the out-of-
// distribution calibration (`vte-trainer ood-eval --calibrate`). Each
// rewrites manifest.pbtxt atomically and reloads the bundle to check that
// the server will accept it.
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

// Embeds every episode of `dataset_path` with the bundle at `version_dir`,
// writes version_dir/search_index.bin and records it in the manifest.
absl::StatusOr<vte::v1::SearchIndexInfo> AddSearchIndex(
    const std::string& version_dir, const std::string& dataset_path,
    const SearchIndexOptions& options);

// Sets manifest.ood of the bundle at `version_dir`.
absl::Status SetOodCalibration(const std::string& version_dir,
                               const vte::v1::OodCalibration& calibration);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_SEARCH_INDEX_EXPORT_H_
