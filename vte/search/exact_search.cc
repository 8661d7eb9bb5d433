// Exact k-nearest-neighbour search: one pass over the points keeping the k
// best in a bounded max-heap. At 10 dims the distance loop is a handful of
// fused multiply-adds per point, so ~1000 points take about a microsecond.
#include <algorithm>
#include <cmath>
#include <queue>
#include <utility>

#include "vte/search/neighbor_search.h"

namespace vte {
namespace {

class ExactSearch final : public NeighborSearch {
 public:
  ExactSearch(absl::Span<const float> points, int dim)
      : points_(points.begin(), points.end()), dim_(dim) {}

  std::vector<SearchHit> Search(absl::Span<const float> query,
                                int k) const override {
    const int64_t n = size();
    const size_t keep = static_cast<size_t>(std::min<int64_t>(k, n));
    if (keep == 0 || static_cast<int>(query.size()) != dim_) return {};
    // max-heap of (squared distance, row): the worst kept hit on top
    std::priority_queue<std::pair<float, int64_t>> best;
    const float* q = query.data();
    for (int64_t r = 0; r < n; ++r) {
      const float* p = points_.data() + r * dim_;
      float d2 = 0.0f;
      for (int j = 0; j < dim_; ++j) {
        const float diff = p[j] - q[j];
        d2 += diff * diff;
      }
      if (best.size() < keep) {
        best.emplace(d2, r);
      } else if (std::make_pair(d2, r) < best.top()) {
        best.pop();
        best.emplace(d2, r);
      }
    }
    std::vector<SearchHit> hits(best.size());
    for (size_t i = hits.size(); i-- > 0;) {
      hits[i] = {best.top().second, std::sqrt(best.top().first)};
      best.pop();
    }
    return hits;
  }
  int64_t size() const override {
    return dim_ == 0 ? 0 : static_cast<int64_t>(points_.size()) / dim_;
  }
  int dim() const override { return dim_; }
  std::string kind() const override { return "exact"; }

 private:
  std::vector<float> points_;
  int dim_;
};

}  // namespace

std::unique_ptr<NeighborSearch> MakeExactSearch(absl::Span<const float> points,
                                                int dim) {
  return std::make_unique<ExactSearch>(points, dim);
}

}  // namespace vte
