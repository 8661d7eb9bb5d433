// The evaluation behind docs/results.md's generated sections, on a tiny real
// bundle and a small real Hopper dataset: it scores the heads' test split
// and the held-out demonstrations (not other rows), its level-mean
// reference matches a hand computation, and the spread, distance and map
// tables have the sizes and values their definitions give.
#include "vte/eval/bundle_evaluation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "tests/bundle/bundle_fixture.h"
#include "tests/test_util/scripted_dataset.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/models/heads_split.h"
#include "vte/serving/servable.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

constexpr int kPerLevel = 8;
constexpr int kHeldOut = 2;
constexpr int kTest = 6;

class BundleEvaluationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = ::testing::TempDir() + "/bundle_evaluation_test_" +
            std::to_string(::getpid());
    std::error_code ec;
    fs::remove_all(root_, ec);
    testing::TinyDims dims;
    dims.obs = 11;
    dims.act = 3;
    dims.heads_test_trajectories = kTest;
    int64_t version = 0;
    testing::MakeAndExportBundle(ModelManifest::VTE, false, root_, "hopper",
                                 &version, dims);
    auto b = LoadBundle(absl::StrCat(root_, "/hopper/", version));
    ASSERT_TRUE(b.ok()) << b.status();
    bundle_ = std::move(*b);
    ds_ = testing::ScriptedHopperDataset(
        {0.5, 0.0, -0.5}, {"low", "medium", "expert"}, kPerLevel, kHeldOut, 20);
    // returns spread within each level, so the level-mean reference is > 0
    for (size_t i = 0; i < ds_.episodes.size(); ++i) {
      EpisodeInfo& e = ds_.episodes[i];
      e.ret = 200.0 * (e.level + 1) + 7.0 * static_cast<double>(i % 5);
    }
    auto emb = EmbedDataset(*bundle_, ds_, 4);
    ASSERT_TRUE(emb.ok()) << emb.status();
    emb_ = std::move(*emb);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  // Rows of the embedding table that are split 0 / split 1, dataset order.
  std::vector<int> Rows(int split) const {
    std::vector<int> rows;
    for (size_t r = 0; r < emb_.episodes.size(); ++r)
      if (ds_.episodes[emb_.episodes[r]].split == split)
        rows.push_back(static_cast<int>(r));
    return rows;
  }

  std::string root_;
  std::unique_ptr<Bundle> bundle_;
  TrajectoryDataset ds_;
  DatasetEmbeddings emb_;
};

TEST_F(BundleEvaluationTest, EmbedsEveryEpisodeInDatasetOrder) {
  ASSERT_EQ(emb_.episodes.size(), ds_.episodes.size());
  for (size_t i = 0; i < emb_.episodes.size(); ++i)
    EXPECT_EQ(emb_.episodes[i], static_cast<int>(i));
  EXPECT_EQ(emb_.dim, 3);
  EXPECT_EQ(emb_.mu.size(), ds_.episodes.size() * 3);
  for (float v : emb_.mu) EXPECT_TRUE(std::isfinite(v));
}

TEST_F(BundleEvaluationTest, ScoresTheHeadsTestSplitAndTheDemonstrations) {
  EvaluationOptions options;
  options.set_size = kHeldOut;
  auto ev = EvaluateBundle(*bundle_, ds_, emb_, options);
  ASSERT_TRUE(ev.ok()) << ev.status();
  EXPECT_EQ(ev->test_trajectories, kTest);
  EXPECT_EQ(ev->demo_trajectories, 3 * kHeldOut);

  // recompute the regression error on the split the manifest defines
  const std::vector<int> train_rows = Rows(0);
  std::vector<int> levels;
  for (int r : train_rows) levels.push_back(ds_.episodes[r].level);
  auto split = SplitForHeads(levels, bundle_->manifest().heads());
  ASSERT_TRUE(split.ok()) << split.status();
  ASSERT_EQ(split->test.size(), static_cast<size_t>(kTest));
  std::vector<float> x;
  for (int i : split->test) {
    const int r = train_rows[i];
    x.insert(x.end(), emb_.mu.begin() + r * 3, emb_.mu.begin() + r * 3 + 3);
  }
  std::vector<float> returns;
  ASSERT_TRUE(bundle_->PredictReturn(x, &returns).ok());
  double err = 0;
  for (size_t k = 0; k < split->test.size(); ++k) {
    const double ret = ds_.episodes[train_rows[split->test[k]]].ret;
    err += std::abs(returns[k] - ret) / ret;
  }
  EXPECT_NEAR(ev->regression_rel_error, err / kTest, 1e-6);

  // the level-mean reference: train-split mean return of the true level
  std::vector<double> sum(3, 0.0);
  std::vector<int> count(3, 0);
  for (int i : split->train) {
    const EpisodeInfo& e = ds_.episodes[train_rows[i]];
    sum[e.level] += e.ret;
    ++count[e.level];
  }
  double ref = 0;
  for (int i : split->test) {
    const EpisodeInfo& e = ds_.episodes[train_rows[i]];
    ref += std::abs(sum[e.level] / count[e.level] - e.ret) / e.ret;
  }
  EXPECT_GT(ev->level_mean_rel_error, 0);
  EXPECT_NEAR(ev->level_mean_rel_error, ref / kTest, 1e-9);
  EXPECT_GE(ev->accuracy, 0);
  EXPECT_LE(ev->accuracy, 1);
}

TEST_F(BundleEvaluationTest, LevelMeanReferenceIsZeroForConstantLevels) {
  for (EpisodeInfo& e : ds_.episodes) e.ret = 100.0 * (e.level + 1);
  auto ev = EvaluateBundle(*bundle_, ds_, emb_, {});
  ASSERT_TRUE(ev.ok()) << ev.status();
  EXPECT_EQ(ev->level_mean_rel_error, 0);
}

TEST_F(BundleEvaluationTest, SpreadDistancesAndMapsFollowTheirDefinitions) {
  EvaluationOptions options;
  options.set_size = kHeldOut;
  auto ev = EvaluateBundle(*bundle_, ds_, emb_, options);
  ASSERT_TRUE(ev.ok()) << ev.status();

  // spread: per-dimension mean and std of the split-0 embeddings
  const std::vector<int> rows = Rows(0);
  ASSERT_EQ(ev->spread_mean.size(), 3u);
  for (int d = 0; d < 3; ++d) {
    double mean = 0;
    for (int r : rows) mean += emb_.mu[r * 3 + d];
    mean /= rows.size();
    double var = 0;
    for (int r : rows) var += std::pow(emb_.mu[r * 3 + d] - mean, 2);
    EXPECT_NEAR(ev->spread_mean[d], mean, 1e-5);
    EXPECT_NEAR(ev->spread_std[d], std::sqrt(var / rows.size()),
                1e-3 * std::sqrt(var / rows.size()) + 1e-6);
  }

  ASSERT_EQ(ev->wasserstein.size(), 3u);
  for (const auto& row : ev->wasserstein) {
    ASSERT_EQ(row.size(), 3u);
    for (double w : row) {
      EXPECT_TRUE(std::isfinite(w));
      EXPECT_GE(w, 0);
    }
  }

  // t-SNE: the test split and the demonstrations; PCA: all split-0 rows
  EXPECT_EQ(ev->tsne.size(), static_cast<size_t>(kTest + 3 * kHeldOut));
  EXPECT_EQ(ev->tsne_levels.size(), ev->tsne.size());
  EXPECT_EQ(ev->pca.size(), rows.size());
  ASSERT_EQ(ev->pca_explained.size(), 2u);
  EXPECT_GE(ev->pca_explained[0], ev->pca_explained[1]);
  EXPECT_LE(ev->pca_explained[0] + ev->pca_explained[1], 1 + 1e-6);
}

}  // namespace
}  // namespace vte
