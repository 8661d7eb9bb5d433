// A bundle's similar-trajectory search index: the raw posterior means of a
// dataset's episodes with what a caller wants to know about each (episode
// id, level, split, return), searched in the z-scored embedding space (the
// manifest's embedding_stats, so that no dimension dominates the distance)
// by the exact or the HNSW backend (neighbor_search.h), chosen by size.
//
// File format (files["search_index"], little-endian): the magic
// "VTESIDX1", uint32 dim, uint64 n, n records {int64 id, int32 level, int32
// split, float32 return}, then n x dim float32 raw means.
//
// Thread safety: Search may be called concurrently.
#ifndef VTE_SEARCH_SEARCH_INDEX_H_
#define VTE_SEARCH_SEARCH_INDEX_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/search/neighbor_search.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct SearchEntry {
  int64_t id = 0;  // episode index in the dataset
  int32_t level = -1;
  int32_t split = 0;
  float episode_return = 0;
};

// The contents of an index file.
struct SearchIndexData {
  int dim = 0;
  std::vector<SearchEntry> entries;
  std::vector<float> embeddings;  // entries.size() x dim, raw means
};

absl::Status WriteSearchIndexFile(const std::string& path,
                                  const SearchIndexData& data);
absl::StatusOr<SearchIndexData> ReadSearchIndexFile(const std::string& path);

// The backend for `entries` entries: exact below info.exact_below (or when
// it is 0), HNSW otherwise.
bool UseExactSearch(const vte::v1::SearchIndexInfo& info, int64_t entries);

class SearchIndex {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Z-scores the embeddings with `stats` (none: raw) and builds the backend
  // UseExactSearch picks. InvalidArgument if the sizes disagree.
  static absl::StatusOr<std::unique_ptr<SearchIndex>> Create(
      SearchIndexData data, const vte::v1::SearchIndexInfo& info,
      const vte::v1::Standardization* stats);

  struct Hit {
    const SearchEntry* entry = nullptr;
    float distance = 0;
  };
  // The k nearest entries of each raw query embedding (queries is N x dim),
  // nearest first.
  std::vector<std::vector<Hit>> Search(absl::Span<const float> queries,
                                       int k) const;

  int dim() const { return data_.dim; }
  int64_t size() const { return static_cast<int64_t>(data_.entries.size()); }
  std::string kind() const { return backend_->kind(); }
  const std::vector<SearchEntry>& entries() const { return data_.entries; }

  // Use Create.
  SearchIndex(Key, SearchIndexData data, std::vector<float> mean,
              std::vector<float> inv_std,
              std::unique_ptr<NeighborSearch> backend);

 private:
  SearchIndexData data_;
  std::vector<float> mean_, inv_std_;  // empty = raw space
  std::unique_ptr<NeighborSearch> backend_;
};

}  // namespace vte

#endif  // VTE_SEARCH_SEARCH_INDEX_H_
