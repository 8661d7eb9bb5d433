// k-nearest-neighbour search over a fixed set of points (Euclidean), with two
// backends: exact brute force (a tight loop over the points, no index) and
// an approximate HNSW graph (hnswlib). bench/search_bench measures both; at
// the shipped dataset sizes (~1000 points of 10 dims) exact search is as
// fast and always right.
//
// Thread safety: Search may be called concurrently.
#ifndef VTE_SEARCH_NEIGHBOR_SEARCH_H_
#define VTE_SEARCH_NEIGHBOR_SEARCH_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace vte {

struct SearchHit {
  int64_t row = 0;     // index of the point
  float distance = 0;  // Euclidean
};

class NeighborSearch {
 public:
  virtual ~NeighborSearch() = default;
  // The min(k, size()) points nearest to `query` (dim() values), nearest
  // first; ties by row.
  virtual std::vector<SearchHit> Search(absl::Span<const float> query,
                                        int k) const = 0;
  virtual int64_t size() const = 0;
  virtual int dim() const = 0;
  virtual std::string kind() const = 0;  // "exact" or "hnsw"
  // HNSW: the query beam width from now on (exact search ignores it). Not
  // thread-safe: call it before searching (the benchmark's sweep).
  virtual void SetQueryBeam(int ef_search) { (void)ef_search; }
};

// Brute force over `points` (n x dim, row-major; copied).
std::unique_ptr<NeighborSearch> MakeExactSearch(absl::Span<const float> points,
                                                int dim);

struct HnswOptions {
  int m = 16;                 // graph degree
  int ef_construction = 200;  // beam width while inserting
  int ef_search = 64;         // beam width of a query (raised to k if less)
  uint64_t seed = 100;        // level assignment
};

// An HNSW graph over `points` (n x dim; copied into the graph), built
// single-threaded in insertion order (deterministic given the seed).
// InvalidArgument for bad options or sizes.
absl::StatusOr<std::unique_ptr<NeighborSearch>> MakeHnswSearch(
    absl::Span<const float> points, int dim, const HnswOptions& options);

}  // namespace vte

#endif  // VTE_SEARCH_NEIGHBOR_SEARCH_H_
