#include "vte/search/search_index.h"

#include <cmath>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {

constexpr char kMagic[8] = {'V', 'T', 'E', 'S', 'I', 'D', 'X', '1'};

template <typename T>
void Put(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

// Reads a T at *pos, advancing it; false past the end.
template <typename T>
bool Get(const std::string& in, size_t* pos, T* value) {
  if (in.size() < *pos + sizeof(T)) return false;
  std::memcpy(value, in.data() + *pos, sizeof(T));
  *pos += sizeof(T);
  return true;
}

}  // namespace

absl::Status WriteSearchIndexFile(const std::string& path,
                                  const SearchIndexData& d) {
  if (d.dim <= 0 ||
      d.embeddings.size() != d.entries.size() * static_cast<size_t>(d.dim)) {
    return absl::InvalidArgumentError(
        absl::StrCat("search index: ", d.embeddings.size(), " values are not ",
                     d.entries.size(), " x ", d.dim));
  }
  std::string out(kMagic, sizeof(kMagic));
  Put<uint32_t>(&out, static_cast<uint32_t>(d.dim));
  Put<uint64_t>(&out, d.entries.size());
  for (const SearchEntry& e : d.entries) {
    Put<int64_t>(&out, e.id);
    Put<int32_t>(&out, e.level);
    Put<int32_t>(&out, e.split);
    Put<float>(&out, e.episode_return);
  }
  out.append(reinterpret_cast<const char*>(d.embeddings.data()),
             d.embeddings.size() * sizeof(float));
  return WriteFileAtomically(path, out);
}

absl::StatusOr<SearchIndexData> ReadSearchIndexFile(const std::string& path) {
  auto bytes = ReadFile(path);
  if (!bytes.ok()) return bytes.status();
  const std::string& in = *bytes;
  auto corrupt = [&](const std::string& why) {
    return absl::DataLossError(
        absl::StrCat(path, ": not a search index file (", why, ")"));
  };
  if (in.size() < sizeof(kMagic) ||
      std::memcmp(in.data(), kMagic, sizeof(kMagic)) != 0) {
    return corrupt("bad magic");
  }
  size_t pos = sizeof(kMagic);
  uint32_t dim = 0;
  uint64_t n = 0;
  if (!Get(in, &pos, &dim) || !Get(in, &pos, &n)) return corrupt("truncated");
  const uint64_t record = 8 + 4 + 4 + 4;
  if (dim == 0 || dim > 4096 ||
      in.size() != pos + n * record + n * dim * sizeof(float)) {
    return corrupt("sizes do not match the header");
  }
  SearchIndexData d;
  d.dim = static_cast<int>(dim);
  d.entries.resize(n);
  for (SearchEntry& e : d.entries) {
    Get(in, &pos, &e.id);
    Get(in, &pos, &e.level);
    Get(in, &pos, &e.split);
    Get(in, &pos, &e.episode_return);
  }
  d.embeddings.resize(n * dim);
  std::memcpy(d.embeddings.data(), in.data() + pos,
              d.embeddings.size() * sizeof(float));
  return d;
}

bool UseExactSearch(const vte::v1::SearchIndexInfo& info, int64_t entries) {
  return info.exact_below() <= 0 || entries < info.exact_below();
}

SearchIndex::SearchIndex(Key, SearchIndexData data, std::vector<float> mean,
                         std::vector<float> inv_std,
                         std::unique_ptr<NeighborSearch> backend)
    : data_(std::move(data)),
      mean_(std::move(mean)),
      inv_std_(std::move(inv_std)),
      backend_(std::move(backend)) {}

absl::StatusOr<std::unique_ptr<SearchIndex>> SearchIndex::Create(
    SearchIndexData data, const vte::v1::SearchIndexInfo& info,
    const vte::v1::Standardization* stats) {
  const int dim = data.dim;
  if (dim <= 0 || data.embeddings.size() !=
                      data.entries.size() * static_cast<size_t>(dim)) {
    return absl::InvalidArgumentError(
        absl::StrCat("search index: ", data.embeddings.size(),
                     " values are not ", data.entries.size(), " x ", dim));
  }
  for (float x : data.embeddings) {
    if (!std::isfinite(x)) {
      return absl::InvalidArgumentError(
          "search index: an embedding is not finite");
    }
  }
  std::vector<float> mean, inv_std;
  if (stats != nullptr) {
    if (stats->mean_size() != dim || stats->std_size() != dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          "search index: dim ", dim, " differs from embedding_stats (",
          stats->mean_size(), ")"));
    }
    for (int j = 0; j < dim; ++j) {
      mean.push_back(stats->mean(j));
      inv_std.push_back(1.0f / stats->std(j));
    }
  }
  std::vector<float> points = data.embeddings;
  if (!mean.empty()) {
    for (size_t i = 0; i < points.size(); ++i) {
      const size_t j = i % dim;
      points[i] = (points[i] - mean[j]) * inv_std[j];
    }
  }
  std::unique_ptr<NeighborSearch> backend;
  const int64_t n = static_cast<int64_t>(data.entries.size());
  if (UseExactSearch(info, n)) {
    backend = MakeExactSearch(points, dim);
  } else {
    HnswOptions o;
    if (info.hnsw_m() > 0) o.m = info.hnsw_m();
    if (info.hnsw_ef_construction() > 0)
      o.ef_construction = info.hnsw_ef_construction();
    if (info.hnsw_ef_search() > 0) o.ef_search = info.hnsw_ef_search();
    auto built = MakeHnswSearch(points, dim, o);
    if (!built.ok()) return built.status();
    backend = *std::move(built);
  }
  return std::make_unique<SearchIndex>(Key(), std::move(data), std::move(mean),
                                       std::move(inv_std), std::move(backend));
}

std::vector<std::vector<SearchIndex::Hit>> SearchIndex::Search(
    absl::Span<const float> queries, int k) const {
  const int dim = data_.dim;
  const size_t n = queries.size() / dim;
  std::vector<std::vector<Hit>> out(n);
  std::vector<float> q(dim);
  for (size_t i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j) {
      const float x = queries[i * dim + j];
      q[j] = mean_.empty() ? x : (x - mean_[j]) * inv_std_[j];
    }
    for (const SearchHit& h : backend_->Search(q, k)) {
      out[i].push_back({&data_.entries[h.row], h.distance});
    }
  }
  return out;
}

}  // namespace vte
