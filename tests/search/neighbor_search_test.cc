#include "vte/search/neighbor_search.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include "vte/search/search_index.h"

namespace vte {
namespace {

std::vector<float> RandomPoints(int n, int dim, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> p(static_cast<size_t>(n) * dim);
  for (float& x : p) x = normal(rng);
  return p;
}

// Every point's distance to `q`, sorted: the reference answer.
std::vector<std::pair<float, int64_t>> Reference(const std::vector<float>& p,
                                                 int dim,
                                                 absl::Span<const float> q) {
  std::vector<std::pair<float, int64_t>> all;
  for (size_t r = 0; r < p.size() / dim; ++r) {
    double d2 = 0;
    for (int j = 0; j < dim; ++j) {
      const double d = p[r * dim + j] - q[j];
      d2 += d * d;
    }
    all.push_back({static_cast<float>(std::sqrt(d2)), static_cast<int64_t>(r)});
  }
  std::sort(all.begin(), all.end());
  return all;
}

TEST(ExactSearchTest, AnswersTheTrueNeighboursNearestFirst) {
  const int dim = 10;
  const auto points = RandomPoints(500, dim, 1);
  auto search = MakeExactSearch(points, dim);
  EXPECT_EQ(search->size(), 500);
  EXPECT_EQ(search->kind(), "exact");
  const auto queries = RandomPoints(20, dim, 2);
  for (int q = 0; q < 20; ++q) {
    auto query = absl::MakeConstSpan(queries).subspan(q * dim, dim);
    const auto want = Reference(points, dim, query);
    const auto hits = search->Search(query, 10);
    ASSERT_EQ(hits.size(), 10u);
    for (int i = 0; i < 10; ++i) {
      EXPECT_EQ(hits[i].row, want[i].second) << "query " << q << " rank " << i;
      EXPECT_NEAR(hits[i].distance, want[i].first, 1e-4);
    }
  }
}

TEST(ExactSearchTest, KLargerThanTheSetAnswersEveryPoint) {
  const auto points = RandomPoints(3, 2, 3);
  auto search = MakeExactSearch(points, 2);
  const float q[2] = {0, 0};
  EXPECT_EQ(search->Search(q, 10).size(), 3u);
  EXPECT_TRUE(search->Search(q, 0).empty());
}

TEST(HnswSearchTest, FindsNearlyAllTrueNeighbours) {
  const int dim = 10, n = 3000, k = 10;
  const auto points = RandomPoints(n, dim, 4);
  auto search = MakeHnswSearch(points, dim, HnswOptions{});
  ASSERT_TRUE(search.ok()) << search.status();
  EXPECT_EQ((*search)->kind(), "hnsw");
  const auto queries = RandomPoints(50, dim, 5);
  int found = 0;
  for (int q = 0; q < 50; ++q) {
    auto query = absl::MakeConstSpan(queries).subspan(q * dim, dim);
    const auto want = Reference(points, dim, query);
    std::set<int64_t> truth;
    for (int i = 0; i < k; ++i) truth.insert(want[i].second);
    const auto hits = (*search)->Search(query, k);
    ASSERT_EQ(hits.size(), static_cast<size_t>(k));
    for (size_t i = 1; i < hits.size(); ++i)
      EXPECT_LE(hits[i - 1].distance, hits[i].distance);
    for (const SearchHit& h : hits) found += truth.count(h.row);
  }
  // recall@10 of HNSW (M 16, ef 64) on 3000 Gaussian points is ~0.99
  EXPECT_GE(found / (50.0 * k), 0.9);
}

TEST(HnswSearchTest, RefusesBadOptions) {
  const auto points = RandomPoints(10, 2, 6);
  HnswOptions o;
  o.m = 1;
  EXPECT_EQ(MakeHnswSearch(points, 2, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeHnswSearch(points, 3, HnswOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

SearchIndexData SmallIndex() {
  SearchIndexData d;
  d.dim = 2;
  for (int i = 0; i < 4; ++i) {
    d.entries.push_back({10 + i, i % 3, i == 3 ? 1 : 0, 100.0f * i});
    d.embeddings.push_back(static_cast<float>(i));
    d.embeddings.push_back(100.0f * i);  // a wide second dimension
  }
  return d;
}

TEST(SearchIndexTest, FileRoundTripsAndCorruptionIsRefused) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "vte_search_index_test.bin")
          .string();
  const SearchIndexData d = SmallIndex();
  ASSERT_TRUE(WriteSearchIndexFile(path, d).ok());
  auto back = ReadSearchIndexFile(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->dim, 2);
  EXPECT_EQ(back->embeddings, d.embeddings);
  ASSERT_EQ(back->entries.size(), 4u);
  EXPECT_EQ(back->entries[3].id, 13);
  EXPECT_EQ(back->entries[3].split, 1);
  EXPECT_EQ(back->entries[2].episode_return, 200.0f);
  // a truncated file
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 3);
  EXPECT_EQ(ReadSearchIndexFile(path).status().code(),
            absl::StatusCode::kDataLoss);
  std::filesystem::remove(path);
}

TEST(SearchIndexTest, DistancesAreInTheZScoredSpace) {
  vte::v1::Standardization stats;
  stats.add_mean(0);
  stats.add_std(1);
  stats.add_mean(0);
  stats.add_std(100);  // brings the second dimension to the first's scale
  auto index = SearchIndex::Create(SmallIndex(), {}, &stats);
  ASSERT_TRUE(index.ok()) << index.status();
  EXPECT_EQ((*index)->kind(), "exact");
  const float q[2] = {1.0f, 100.0f};
  const auto hits = (*index)->Search(q, 3);
  ASSERT_EQ(hits.size(), 1u);
  ASSERT_EQ(hits[0].size(), 3u);
  EXPECT_EQ(hits[0][0].entry->id, 11);
  EXPECT_NEAR(hits[0][0].distance, 0.0, 1e-6);
  EXPECT_NEAR(hits[0][1].distance, std::sqrt(2.0), 1e-5);
}

TEST(SearchIndexTest, PicksHnswAtTheThreshold) {
  vte::v1::SearchIndexInfo info;
  info.set_exact_below(4);
  auto index = SearchIndex::Create(SmallIndex(), info, nullptr);
  ASSERT_TRUE(index.ok());
  EXPECT_EQ((*index)->kind(), "hnsw");
  info.set_exact_below(5);
  EXPECT_TRUE(UseExactSearch(info, 4));
  info.set_exact_below(0);
  EXPECT_TRUE(UseExactSearch(info, 1000000));
}

}  // namespace
}  // namespace vte
