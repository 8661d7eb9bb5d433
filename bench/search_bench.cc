// Similar-trajectory search: exact (brute force) against HNSW (hnswlib) at
// the shipped datasets' sizes and up to a synthetic 1e6-entry index. For
// each size: build time, per-query latency (median and p99 of single
// queries, this thread's wall time), and recall@k of HNSW against exact.
//
// Points are 10-dim embeddings: those of a bundle's search index file
// (--index, z-scored as the server z-scores them is not needed for timing,
// so raw) or synthetic Gaussian clusters like trained embeddings (three
// level clusters, unit spread, centres 4 apart). Queries are points of the
// same distribution that are not in the index.
//
//   search_bench [--sizes=930,1000,10000,100000,1000000] [--index=FILE,...]
//                [--queries=1000] [--k=10] [--m=16] [--ef_construction=200]
//                [--ef_search=16,64,256] [--seed=1]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"
#include "vte/search/neighbor_search.h"
#include "vte/search/search_index.h"
#include "vte/util/cli.h"
#include "vte/util/random.h"

namespace vte {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::vector<int64_t> ParseList(const std::string& s) {
  std::vector<int64_t> out;
  for (absl::string_view part : absl::StrSplit(s, ',', absl::SkipEmpty())) {
    int64_t v = 0;
    if (absl::SimpleAtoi(part, &v)) out.push_back(v);
  }
  return out;
}

// n points of the synthetic embedding distribution.
std::vector<float> Synthetic(int64_t n, int dim, Rng& rng) {
  std::vector<float> p(static_cast<size_t>(n) * dim);
  for (int64_t i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j)
      p[i * dim + j] = static_cast<float>(rng.Normal());
    p[i * dim + (i % 3)] += 4.0f;
  }
  return p;
}

struct Latency {
  double median_us = 0, p99_us = 0;
};

Latency Measure(const NeighborSearch& s, const std::vector<float>& queries,
                int dim, int k, std::vector<std::vector<SearchHit>>* hits) {
  const size_t q = queries.size() / dim;
  std::vector<double> us(q);
  hits->resize(q);
  for (size_t i = 0; i < q; ++i) {
    const auto a = Clock::now();
    (*hits)[i] =
        s.Search(absl::MakeConstSpan(queries).subspan(i * dim, dim), k);
    us[i] = 1e6 * Seconds(a, Clock::now());
  }
  std::sort(us.begin(), us.end());
  return {us[q / 2], us[std::min(q - 1, q * 99 / 100)]};
}

double Recall(const std::vector<std::vector<SearchHit>>& truth,
              const std::vector<std::vector<SearchHit>>& got) {
  double found = 0, total = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    std::set<int64_t> t;
    for (const SearchHit& h : truth[i]) t.insert(h.row);
    for (const SearchHit& h : got[i]) found += t.count(h.row);
    total += truth[i].size();
  }
  return total == 0 ? 0 : found / total;
}

// Tie-aware recall: the share of returned hits no farther than the true
// k-th neighbour (a hit that swaps places with an equally distant point
// counts as found; near-duplicate embeddings make such ties common).
double DistanceRecall(const std::vector<std::vector<SearchHit>>& truth,
                      const std::vector<std::vector<SearchHit>>& got) {
  double found = 0, total = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (truth[i].empty()) continue;
    const float kth = truth[i].back().distance;
    for (const SearchHit& h : got[i])
      found += h.distance <= kth * (1 + 1e-5f) + 1e-7f;
    total += truth[i].size();
  }
  return total == 0 ? 0 : found / total;
}

void Run(const std::string& what, const std::vector<float>& points,
         const std::vector<float>& queries, int dim, int k,
         const HnswOptions& base, const std::vector<int64_t>& ef_search) {
  const int64_t n = static_cast<int64_t>(points.size()) / dim;
  auto t0 = Clock::now();
  auto exact = MakeExactSearch(points, dim);
  const double exact_build = Seconds(t0, Clock::now());
  std::vector<std::vector<SearchHit>> truth, got;
  const Latency le = Measure(*exact, queries, dim, k, &truth);
  std::printf("| %s | %lld | exact | %.3f | %.1f | %.1f | 1.000 | 1.000 |\n",
              what.c_str(), static_cast<long long>(n), exact_build,
              le.median_us, le.p99_us);
  std::fflush(stdout);
  t0 = Clock::now();
  auto hnsw = MakeHnswSearch(points, dim, base);
  const double hnsw_build = Seconds(t0, Clock::now());
  if (!hnsw.ok()) {
    std::printf("| %s | %lld | hnsw | failed: %s | | | | |\n", what.c_str(),
                static_cast<long long>(n),
                std::string(hnsw.status().message()).c_str());
    return;
  }
  for (int64_t ef : ef_search) {
    NeighborSearch* s = hnsw->get();
    s->SetQueryBeam(static_cast<int>(ef));
    const Latency lh = Measure(*s, queries, dim, k, &got);
    std::printf(
        "| %s | %lld | hnsw M=%d efC=%d ef=%lld | %.3f | %.1f | %.1f | %.3f "
        "| %.3f |\n",
        what.c_str(), static_cast<long long>(n), base.m, base.ef_construction,
        static_cast<long long>(ef), hnsw_build, lh.median_us, lh.p99_us,
        Recall(truth, got), DistanceRecall(truth, got));
    std::fflush(stdout);
  }
}

int Main(int argc, char** argv) {
  std::string sizes = "930,1000,10000,100000,1000000", index_files,
              ef_list = "16,64,256";
  int queries = 1000, k = 10;
  int64_t seed = 1;
  HnswOptions hnsw;
  FlagSet flags;
  flags.String("sizes", &sizes, "synthetic index sizes");
  flags.String("index", &index_files,
               "search index files of real bundles (comma-separated)");
  flags.Int("queries", &queries, "queries per size");
  flags.Int("k", &k, "neighbours per query");
  flags.Int("m", &hnsw.m, "HNSW graph degree");
  flags.Int("ef_construction", &hnsw.ef_construction, "HNSW build beam");
  flags.String("ef_search", &ef_list, "HNSW query beams (comma-separated)");
  flags.Int("seed", &seed, "seed of the synthetic points");
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc =
          ParseCommandFlags("search_bench", "[--flag=value ...]", args, flags);
      rc >= 0) {
    return rc;
  }
  const std::vector<int64_t> efs = ParseList(ef_list);
  if (efs.empty() || queries < 1 || k < 1) {
    std::fprintf(stderr, "search_bench: bad --ef_search, --queries or --k\n");
    return 2;
  }
  hnsw.ef_search = static_cast<int>(efs.front());
  const int dim = 10;
  std::printf(
      "recall@%d of HNSW against exact search; latency of one query (us, "
      "median and p99 over %d queries); build in s\n\n",
      k, queries);
  std::printf(
      "| index | entries | method | build s | median us | p99 us | "
      "recall@%d | by distance |\n|---|---|---|---|---|---|---|---|\n",
      k);
  Rng rng(static_cast<uint64_t>(seed));
  for (const std::string& file : std::vector<std::string>(
           absl::StrSplit(index_files, ',', absl::SkipEmpty()))) {
    auto data = ReadSearchIndexFile(file);
    if (!data.ok()) {
      std::fprintf(stderr, "search_bench: %s\n",
                   std::string(data.status().message()).c_str());
      return 1;
    }
    // queries: index points moved by a little noise (nearby trajectories)
    std::vector<float> q;
    const int64_t n = static_cast<int64_t>(data->entries.size());
    const int d = data->dim;
    for (int i = 0; i < queries; ++i) {
      const int64_t r = static_cast<int64_t>(rng.NextU64() % n);
      for (int j = 0; j < d; ++j)
        q.push_back(data->embeddings[r * d + j] +
                    0.1f * static_cast<float>(rng.Normal()));
    }
    Run(file, data->embeddings, q, d, k, hnsw, efs);
  }
  for (int64_t n : ParseList(sizes)) {
    const std::vector<float> points = Synthetic(n, dim, rng);
    const std::vector<float> q = Synthetic(queries, dim, rng);
    Run("synthetic", points, q, dim, k, hnsw, efs);
  }
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
