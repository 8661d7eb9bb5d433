// The downstream heads: the relative error (hand values), the stratified
// split, the classifier and regressor on toy embeddings, best-validation
// selection, save/load, the collapse check, and RunHeads' output folder.
#include "vte/models/heads.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "vte/models/heads_training.h"
#include "vte/nn/compute_threads.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::HeadsConfig;

HeadsConfig PaperConfig() {
  HeadsConfig c;
  c.add_hidden(250);
  c.add_hidden(100);
  c.set_lr(1e-3);
  c.set_batch_size(64);
  c.set_epochs(80);
  c.set_test_trajectories(82);
  c.set_validation_fraction(0.1);
  c.set_seed(3);
  return c;
}

// 300 embeddings per level in 10-d: level l is centred at 3 l along a
// random direction (separable), and its return is 1000 (l + 1) + 200 x_0
// (a smooth function of the embedding).
struct Toy {
  torch::Tensor x;
  std::vector<int> levels;
  std::vector<double> returns;
};
Toy MakeToy(int per_level, uint64_t seed) {
  Toy t;
  Rng rng(seed);
  std::vector<float> data;
  for (int i = 0; i < per_level; ++i) {
    for (int l = 0; l < 3; ++l) {
      std::vector<float> e(10);
      for (int d = 0; d < 10; ++d)
        e[d] = static_cast<float>(0.5 * rng.Normal() + (d < 3 ? 3.0 * l : 0.0));
      data.insert(data.end(), e.begin(), e.end());
      t.levels.push_back(l);
      t.returns.push_back(1000.0 * (l + 1) + 200.0 * e[0]);
    }
  }
  t.x =
      torch::from_blob(data.data(), {static_cast<int64_t>(t.levels.size()), 10})
          .clone();
  return t;
}

class HeadsTest : public ::testing::Test {
 protected:
  void SetUp() override { SetComputeThreads(1); }
};

TEST_F(HeadsTest, RelativeErrorMatchesAHandComputedValue) {
  const auto y = torch::tensor({100.0f, -50.0f, 200.0f});
  const auto y_hat = torch::tensor({110.0f, -40.0f, 100.0f});
  // (10 / 100 + 10 / 50 + 100 / 200) / 3
  EXPECT_NEAR(RelativeError(y_hat, y).item<double>(), (0.1 + 0.2 + 0.5) / 3.0,
              1e-6);
  EXPECT_EQ(RelativeError(y, y).item<float>(), 0.0f);
}

TEST_F(HeadsTest, SplitIsStratifiedSeededAndDisjoint) {
  std::vector<int> levels;
  for (int i = 0; i < 900; ++i) levels.push_back(i % 3);
  auto split = SplitForHeads(levels, PaperConfig());
  ASSERT_TRUE(split.ok()) << split.status();
  EXPECT_EQ(split->test.size(), 82u);
  EXPECT_EQ(split->validation.size(), 82u);  // 10% of the other 818
  EXPECT_EQ(split->train.size(), 736u);
  std::set<int> all;
  for (const auto* part : {&split->train, &split->validation, &split->test})
    all.insert(part->begin(), part->end());
  EXPECT_EQ(all.size(), 900u);
  std::vector<int> per_level(3, 0);
  for (int i : split->test) ++per_level[levels[i]];
  for (int c : per_level) EXPECT_TRUE(c == 27 || c == 28) << c;
  auto again = SplitForHeads(levels, PaperConfig());
  EXPECT_EQ(again->test, split->test);
  HeadsConfig other = PaperConfig();
  other.set_seed(4);
  EXPECT_NE(SplitForHeads(levels, other)->test, split->test);
  // too few examples and unknown levels are refused
  EXPECT_FALSE(SplitForHeads(std::vector<int>(50, 0), PaperConfig()).ok());
  levels[5] = -1;
  EXPECT_FALSE(SplitForHeads(levels, PaperConfig()).ok());
}

TEST_F(HeadsTest, ClassifierReachesHighAccuracyOnSeparableEmbeddings) {
  const Toy toy = MakeToy(300, 1);
  auto split = SplitForHeads(toy.levels, PaperConfig());
  ASSERT_TRUE(split.ok());
  auto r = TrainClassifier(toy.x, toy.levels, 3, *split, PaperConfig());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GE(r->test_metric, 0.97);
  ASSERT_EQ(r->val_loss.size(), 80u);
  // the kept parameters are those of the lowest validation loss
  const double min_val =
      *std::min_element(r->val_loss.begin(), r->val_loss.end());
  EXPECT_EQ(r->best_val_loss, min_val);
  EXPECT_EQ(r->val_loss[r->best_epoch - 1], min_val);
  torch::NoGradGuard no_grad;
  std::vector<int64_t> val(split->validation.begin(), split->validation.end());
  std::vector<int64_t> val_labels;
  for (int i : split->validation) val_labels.push_back(toy.levels[i]);
  const auto logits =
      r->head->forward(toy.x.index_select(0, torch::tensor(val)));
  EXPECT_NEAR(torch::cross_entropy_loss(logits, torch::tensor(val_labels))
                  .item<double>(),
              min_val, 1e-5);
  // inputs are z-scored with the training split's statistics
  std::vector<int64_t> train(split->train.begin(), split->train.end());
  EXPECT_TRUE(torch::allclose(
      r->head->input_mean(),
      toy.x.index_select(0, torch::tensor(train)).mean(0), 1e-5, 1e-5));
}

TEST_F(HeadsTest, RegressorLossIsTheRelativeErrorAndItIsSmall) {
  const Toy toy = MakeToy(300, 2);
  auto split = SplitForHeads(toy.levels, PaperConfig());
  ASSERT_TRUE(split.ok());
  auto r = TrainRegressor(toy.x, toy.returns, *split, PaperConfig());
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT(r->test_metric, 0.05);
  // the reported validation loss is the relative error of the returns in
  // their own units
  torch::NoGradGuard no_grad;
  std::vector<int64_t> val(split->validation.begin(), split->validation.end());
  std::vector<float> y;
  for (int i : split->validation)
    y.push_back(static_cast<float>(toy.returns[i]));
  const auto pred =
      r->head->forward(toy.x.index_select(0, torch::tensor(val))).squeeze(1);
  EXPECT_NEAR(RelativeError(pred, torch::tensor(y)).item<double>(),
              r->best_val_loss, 1e-5);
  EXPECT_EQ(r->val_metric_at_best, r->best_val_loss);
  // target statistics of the training split
  double mean = 0;
  for (int i : split->train) mean += toy.returns[i];
  mean /= split->train.size();
  EXPECT_NEAR(r->head->target_mean()[0].item<double>(), mean, 1e-2);
}

TEST_F(HeadsTest, SaveAndLoadGiveIdenticalOutputs) {
  const Toy toy = MakeToy(40, 3);
  HeadsConfig c = PaperConfig();
  c.set_epochs(3);
  c.set_test_trajectories(12);
  auto split = SplitForHeads(toy.levels, c);
  auto r = TrainRegressor(toy.x, toy.returns, *split, c);
  ASSERT_TRUE(r.ok());
  const std::string path = ::testing::TempDir() + "/heads_test_" +
                           std::to_string(::getpid()) + ".pt";
  ASSERT_TRUE(SaveHead(r->head, path).ok());
  auto loaded = LoadHead(path, 10, {250, 100}, 1);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(r->head->forward(toy.x), (*loaded)->forward(toy.x)));
  EXPECT_FALSE(LoadHead(path, 10, {64}, 1).ok());
  fs::remove(path);
}

TEST_F(HeadsTest, SpreadDetectsACollapsedEmbedding) {
  auto collapsed = torch::full({50, 10}, 0.85f) + 1e-4 * torch::randn({50, 10});
  const EmbeddingSpread s = ComputeSpread(collapsed);
  ASSERT_EQ(s.std.size(), 10u);
  EXPECT_LT(s.max_std, 1e-3);
  EXPECT_NEAR(s.mean[0], 0.85, 1e-3);
  const EmbeddingSpread t = ComputeSpread(MakeToy(50, 4).x);
  EXPECT_GT(t.min_std, 0.3);
}

TEST_F(HeadsTest, RunHeadsWritesWeightsLogsAndMetrics) {
  const Toy toy = MakeToy(60, 5);
  EmbeddingTable table;
  table.e = toy.x;
  for (size_t i = 0; i < toy.levels.size(); ++i) {
    table.episodes.push_back(static_cast<int>(i));
    table.levels.push_back(toy.levels[i]);
    table.splits.push_back(i % 20 == 0 ? 1 : 0);  // held-out rows are not used
    table.returns.push_back(toy.returns[i]);
  }
  HeadsConfig c = PaperConfig();
  c.set_epochs(20);
  c.set_test_trajectories(30);
  const std::string dir =
      ::testing::TempDir() + "/heads_run_" + std::to_string(::getpid());
  auto report = RunHeads(table, {"low", "medium", "expert"}, c, dir, "toy");
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->rows.size(), 180u - 9u);
  EXPECT_EQ(report->split.test.size(), 30u);
  EXPECT_GE(report->accuracy, 0.9);
  for (const char* f : {"classifier.pt", "regressor.pt", "heads.csv",
                        "heads_curves.svg", "heads.pbtxt"}) {
    EXPECT_TRUE(FileExists(dir + "/" + f)) << f;
  }
  auto m = ReadTextProto<vte::v1::ModelManifest>(dir + "/heads.pbtxt");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->metrics().at("accuracy"), report->accuracy);
  EXPECT_EQ(m->metrics().at("regression_rel_error"),
            report->regression_rel_error);
  EXPECT_EQ(m->level_names_size(), 3);
  EXPECT_GT(m->return_std(), 0);
  auto log = CsvWriter::Read(dir + "/heads.csv");
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->rows.size(), 20u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vte
