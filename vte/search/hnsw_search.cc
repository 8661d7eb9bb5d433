// The approximate backend: hnswlib's HierarchicalNSW over the L2 space
// (which works in squared distances; we answer square roots).
#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "absl/strings/str_cat.h"
#include "vte/search/neighbor_search.h"

namespace vte {
namespace {

class HnswSearch final : public NeighborSearch {
 public:
  HnswSearch(int dim, int64_t n, const HnswOptions& o)
      : dim_(dim),
        n_(n),
        space_(static_cast<size_t>(dim)),
        graph_(&space_, static_cast<size_t>(std::max<int64_t>(n, 1)),
               static_cast<size_t>(o.m), static_cast<size_t>(o.ef_construction),
               static_cast<size_t>(o.seed)) {
    graph_.setEf(static_cast<size_t>(o.ef_search));
  }

  void Add(const float* point, int64_t row) {
    graph_.addPoint(point, static_cast<hnswlib::labeltype>(row));
  }

  std::vector<SearchHit> Search(absl::Span<const float> query,
                                int k) const override {
    const size_t keep = static_cast<size_t>(std::min<int64_t>(k, n_));
    if (keep == 0 || static_cast<int>(query.size()) != dim_) return {};
    // farthest first
    auto found = graph_.searchKnn(query.data(), keep);
    std::vector<SearchHit> hits(found.size());
    for (size_t i = hits.size(); i-- > 0;) {
      hits[i] = {static_cast<int64_t>(found.top().second),
                 std::sqrt(std::max(0.0f, found.top().first))};
      found.pop();
    }
    // equal distances in row order, as the exact backend answers
    std::stable_sort(hits.begin(), hits.end(),
                     [](const SearchHit& a, const SearchHit& b) {
                       return a.distance < b.distance ||
                              (a.distance == b.distance && a.row < b.row);
                     });
    return hits;
  }
  int64_t size() const override { return n_; }
  int dim() const override { return dim_; }
  std::string kind() const override { return "hnsw"; }
  void SetQueryBeam(int ef_search) override {
    graph_.setEf(static_cast<size_t>(std::max(ef_search, 1)));
  }

 private:
  int dim_;
  int64_t n_;
  hnswlib::L2Space space_;
  hnswlib::HierarchicalNSW<float> graph_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<NeighborSearch>> MakeHnswSearch(
    absl::Span<const float> points, int dim, const HnswOptions& options) {
  if (dim <= 0 || points.size() % static_cast<size_t>(dim) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "hnsw: ", points.size(), " values are not N x ", dim, " points"));
  }
  if (options.m < 2 || options.ef_construction < 1 || options.ef_search < 1) {
    return absl::InvalidArgumentError(
        "hnsw: needs m >= 2, ef_construction >= 1 and ef_search >= 1");
  }
  const int64_t n = static_cast<int64_t>(points.size()) / dim;
  try {
    auto search = std::make_unique<HnswSearch>(dim, n, options);
    for (int64_t r = 0; r < n; ++r) search->Add(points.data() + r * dim, r);
    return search;
  } catch (const std::exception& e) {
    return absl::ResourceExhaustedError(
        absl::StrCat("hnsw: cannot build the graph: ", e.what()));
  }
}

}  // namespace vte
