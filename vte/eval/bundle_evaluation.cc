#include "vte/eval/bundle_evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "vte/eval/heads_rows.h"
#include "vte/math/pca.h"
#include "vte/math/tsne.h"
#include "vte/math/wasserstein.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Scores {
  double accuracy = 0;
  double rel_error = 0;
};

// Accuracy and mean relative return error of `rows` (indices into the
// embedding table) through the bundle's heads.
absl::StatusOr<Scores> Score(const Bundle& bundle, const TrajectoryDataset& ds,
                             const DatasetEmbeddings& emb,
                             const std::vector<int>& rows) {
  Scores s;
  if (rows.empty()) return s;
  const int dim = emb.dim;
  std::vector<float> x;
  x.reserve(rows.size() * dim);
  for (int r : rows) {
    x.insert(x.end(), emb.mu.begin() + static_cast<int64_t>(r) * dim,
             emb.mu.begin() + static_cast<int64_t>(r + 1) * dim);
  }
  std::vector<float> probs, returns;
  VTE_RETURN_IF_ERROR(bundle.Classify(x, &probs));
  VTE_RETURN_IF_ERROR(bundle.PredictReturn(x, &returns));
  const int levels = bundle.manifest().level_names_size();
  int correct = 0;
  double err = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const EpisodeInfo& e = ds.episodes[emb.episodes[rows[i]]];
    const float* p = probs.data() + i * levels;
    const int predicted = static_cast<int>(std::max_element(p, p + levels) - p);
    correct += predicted == e.level;
    err += std::abs(returns[i] - e.ret) / std::max(std::abs(e.ret), 1e-8);
  }
  s.accuracy = static_cast<double>(correct) / rows.size();
  s.rel_error = err / rows.size();
  return s;
}

}  // namespace

absl::StatusOr<BundleEvaluation> EvaluateBundle(
    const Bundle& bundle, const TrajectoryDataset& ds,
    const DatasetEmbeddings& emb, const EvaluationOptions& options) {
  const auto& m = bundle.manifest();
  const int dim = emb.dim;
  const int num_levels = m.level_names_size();
  BundleEvaluation ev;

  VTE_ASSIGN_OR_RETURN(HeadsRows split, SplitEmbeddingRowsForHeads(ds, emb, m));
  const std::vector<int>& rows = split.rows;
  const std::vector<int>& test = split.test;
  const std::vector<int>& demos = split.demos;
  VTE_ASSIGN_OR_RETURN(Scores test_scores, Score(bundle, ds, emb, test));
  ev.test_trajectories = static_cast<int>(test.size());
  ev.accuracy = test_scores.accuracy;
  ev.regression_rel_error = test_scores.rel_error;
  std::vector<double> level_sum(num_levels, 0.0);
  std::vector<int> level_count(num_levels, 0);
  for (int r : split.train) {
    const EpisodeInfo& e = ds.episodes[emb.episodes[r]];
    level_sum[e.level] += e.ret;
    ++level_count[e.level];
  }
  double level_mean_err = 0;
  for (int r : test) {
    const EpisodeInfo& e = ds.episodes[emb.episodes[r]];
    const double mean = level_sum[e.level] / std::max(level_count[e.level], 1);
    level_mean_err += std::abs(mean - e.ret) / std::max(std::abs(e.ret), 1e-8);
  }
  ev.level_mean_rel_error = test.empty() ? 0 : level_mean_err / test.size();
  VTE_ASSIGN_OR_RETURN(Scores demo_scores, Score(bundle, ds, emb, demos));
  ev.demo_trajectories = static_cast<int>(demos.size());
  ev.demo_accuracy = demo_scores.accuracy;
  ev.demo_regression_rel_error = demo_scores.rel_error;

  // spread of the raw embeddings over the training episodes, and the
  // statistics that z-score them for the distances and maps
  ev.spread_mean.assign(dim, 0.0);
  ev.spread_std.assign(dim, 0.0);
  for (int r : rows) {
    for (int d = 0; d < dim; ++d) ev.spread_mean[d] += emb.mu[r * dim + d];
  }
  for (double& v : ev.spread_mean) v /= std::max<size_t>(rows.size(), 1);
  for (int r : rows) {
    for (int d = 0; d < dim; ++d) {
      const double c = emb.mu[r * dim + d] - ev.spread_mean[d];
      ev.spread_std[d] += c * c;
    }
  }
  for (double& v : ev.spread_std)
    v = std::sqrt(v / std::max<size_t>(rows.size(), 1));
  auto z = [&](int r) {
    std::vector<double> p(dim);
    for (int d = 0; d < dim; ++d) {
      p[d] = (emb.mu[r * dim + d] - ev.spread_mean[d]) /
             std::max(ev.spread_std[d], 1e-12);
    }
    return p;
  };

  // Wasserstein: demonstrations of each level against test episodes of
  // each level, `set_size` of each drawn with a seeded shuffle
  Rng rng(options.seed);
  auto draw = [&](const std::vector<int>& pool, int level) {
    std::vector<int> members;
    for (int r : pool) {
      if (ds.episodes[emb.episodes[r]].level == level) members.push_back(r);
    }
    for (size_t i = members.size(); i > 1; --i)
      std::swap(members[i - 1], members[rng.UniformInt(i)]);
    std::vector<std::vector<double>> set;
    if (static_cast<int>(members.size()) < options.set_size) return set;
    for (int i = 0; i < options.set_size; ++i) set.push_back(z(members[i]));
    return set;
  };
  std::vector<std::vector<std::vector<double>>> demo_sets, test_sets;
  for (int l = 0; l < num_levels; ++l) {
    demo_sets.push_back(draw(demos, l));
    test_sets.push_back(draw(test, l));
  }
  ev.wasserstein.assign(num_levels, std::vector<double>(num_levels, kNaN));
  for (int a = 0; a < num_levels; ++a) {
    for (int b = 0; b < num_levels; ++b) {
      if (demo_sets[a].empty() || test_sets[b].empty()) continue;
      VTE_ASSIGN_OR_RETURN(ev.wasserstein[a][b],
                           WassersteinDistance(demo_sets[a], test_sets[b], 2));
    }
  }

  // t-SNE of the test split and the demonstrations
  std::vector<std::vector<double>> points;
  for (const auto* part : {&test, &demos}) {
    for (int r : *part) {
      points.push_back(z(r));
      ev.tsne_levels.push_back(ds.episodes[emb.episodes[r]].level);
    }
  }
  if (static_cast<double>(points.size()) > options.tsne_perplexity + 1) {
    TsneOptions topt;
    topt.perplexity = options.tsne_perplexity;
    topt.seed = options.seed;
    VTE_ASSIGN_OR_RETURN(ev.tsne, Tsne(points, topt));
  } else {
    ev.tsne_levels.clear();
  }

  // PCA of every training episode
  points.clear();
  for (int r : rows) {
    points.push_back(z(r));
    ev.pca_levels.push_back(ds.episodes[emb.episodes[r]].level);
  }
  VTE_ASSIGN_OR_RETURN(PcaResult pca, Pca(points, std::min(2, dim)));
  for (const auto& p : pca.projected)
    ev.pca.push_back({p[0], p.size() > 1 ? p[1] : 0.0});
  ev.pca_explained = pca.explained_variance_ratio;
  return ev;
}

}  // namespace vte
