#include "vte/report/evaluation_report.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/env/tasks.h"
#include "vte/plot/plot.h"
#include "vte/report/paper_numbers.h"
#include "vte/report/report_section.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/status_macros.h"
#include "vte/util/version_folders.h"

namespace vte {

namespace fs = std::filesystem;
namespace {

using vte::v1::ModelManifest;

// The paper's accuracy and regression error of an encoder on an
// environment (configs/paper_numbers.pbtxt; docs/method.md section 7).
struct PaperRow {
  double accuracy = -1, rel_error = -1;  // -1: not reported
};
PaperRow PaperRowFor(const vte::v1::PaperNumbers& paper,
                     const std::string& env_id, ModelManifest::Encoder enc) {
  const char* method = enc == ModelManifest::VTE       ? "vte"
                       : enc == ModelManifest::VTE_MLP ? "vte-mlp"
                       : enc == ModelManifest::GCPC_NR ? "gcpc-nr"
                                                       : nullptr;
  const auto* env = PaperFiguresFor(paper, env_id);
  const auto* m = method && env ? PaperFiguresFor(*env, method) : nullptr;
  if (m == nullptr) return {};
  return {m->has_accuracy_pct() ? m->accuracy_pct() : -1,
          m->has_regression_error_pct() ? m->regression_error_pct() : -1};
}

// "1.9 / 0.8 / 0.8 %% for Hopper / Walker2d / HalfCheetah, where the
// paper's regression errors (3.1 / 0.7 / 0.8 %%) sit": over the environments
// whose level returns the paper gives, the level-mean answer's relative
// error for normal level bands, E|x - mean| = sqrt(2 / pi) std.
std::string PaperLevelMeanReference(const vte::v1::PaperNumbers& paper) {
  std::vector<std::string> refs, names, vte_errors;
  for (const auto& env : paper.envs()) {
    if (env.level_returns().empty()) continue;
    double sum = 0;
    for (const auto& l : env.level_returns())
      sum += std::sqrt(2 / M_PI) * l.std() / l.mean();
    refs.push_back(
        absl::StrFormat("%.1f", 100 * sum / env.level_returns_size()));
    names.push_back(env.env_id().substr(0, env.env_id().find('-')));
    const auto* vte = PaperFiguresFor(env, "vte");
    vte_errors.push_back(
        vte && vte->has_regression_error_pct()
            ? absl::StrFormat("%.1f", vte->regression_error_pct())
            : "-");
  }
  return absl::StrCat(absl::StrJoin(refs, " / "), " % for ",
                      absl::StrJoin(names, " / "),
                      ", where the paper's regression errors (",
                      absl::StrJoin(vte_errors, " / "), " %) sit");
}

std::string MethodName(ModelManifest::Encoder e) {
  switch (e) {
    case ModelManifest::VTE:
      return "VTE";
    case ModelManifest::VTE_MLP:
      return "VTE-MLP";
    case ModelManifest::SKILL_POOLING:
      return "skill pooling";
    case ModelManifest::GCPC:
      return "GCPC";
    case ModelManifest::GCPC_NR:
      return "GCPC-NR";
    default:
      return "?";
  }
}

std::string Pct(double v) { return absl::StrFormat("%.1f %%", 100 * v); }
std::string PaperPct(double v) {
  return v < 0 ? "-" : absl::StrFormat("%.1f %%", v);
}

}  // namespace

absl::Status WriteEvaluationFigures(const EvaluatedBundle& e,
                                    const TrajectoryDataset& ds,
                                    const std::string& figures) {
  const auto& m = e.bundle->manifest();
  const std::string title =
      absl::StrCat(m.env_id(), " ", MethodName(m.encoder()));
  auto by_level = [&](const std::vector<std::array<double, 2>>& pts,
                      const std::vector<int>& levels) {
    std::vector<Series> series(ds.attrs.level_names.size());
    for (size_t l = 0; l < series.size(); ++l)
      series[l].name = ds.attrs.level_names[l];
    for (size_t i = 0; i < pts.size(); ++i) {
      series[levels[i]].x.push_back(pts[i][0]);
      series[levels[i]].y.push_back(pts[i][1]);
    }
    return series;
  };
  ChartOptions opt;
  if (!e.eval.tsne.empty()) {
    opt.title = absl::StrCat(title, ": t-SNE (perplexity 3) of test + demos");
    opt.x_label = "t-SNE 1";
    opt.y_label = "t-SNE 2";
    if (auto s = WriteSvg(
            absl::StrCat(figures, "/", e.name, "_tsne.svg"),
            ScatterPlotSvg(by_level(e.eval.tsne, e.eval.tsne_levels), opt));
        !s.ok())
      return s;
  }
  opt.title = absl::StrCat(title, ": PCA of the training embeddings");
  opt.x_label = absl::StrFormat(
      "PC 1 (%.0f %%)",
      100 * (e.eval.pca_explained.empty() ? 0.0 : e.eval.pca_explained[0]));
  opt.y_label = absl::StrFormat(
      "PC 2 (%.0f %%)",
      100 * (e.eval.pca_explained.size() < 2 ? 0.0 : e.eval.pca_explained[1]));
  if (auto s = WriteSvg(
          absl::StrCat(figures, "/", e.name, "_pca.svg"),
          ScatterPlotSvg(by_level(e.eval.pca, e.eval.pca_levels), opt));
      !s.ok())
    return s;
  std::vector<std::string> rows, cols;
  for (const auto& n : ds.attrs.level_names) {
    rows.push_back(absl::StrCat(n, " demos"));
    cols.push_back(absl::StrCat(n, " test"));
  }
  opt = ChartOptions();
  opt.title = absl::StrCat(title, ": W2 between sets of 10 embeddings");
  return WriteSvg(absl::StrCat(figures, "/", e.name, "_wasserstein.svg"),
                  HeatMapSvg(e.eval.wasserstein, rows, cols, opt));
}

std::string EvaluationSection(
    const std::string& env_id, const std::string& command,
    const std::string& dataset_path, uint64_t dataset_digest,
    const std::vector<EvaluatedBundle>& all, const std::string& figures_rel,
    const TrajectoryDataset& ds, const vte::v1::PaperNumbers& paper_numbers) {
  std::string md = absl::StrCat("### ", env_id, "\n\n");
  absl::StrAppend(
      &md, "Generated by `", command, "` on `", dataset_path,
      absl::StrFormat("` (FNV-1a 64 %016x, %d episodes)", dataset_digest,
                      ds.num_episodes()),
      "; every number goes through the exported bundle's Embed / Classify "
      "/ PredictReturn, as served.\n\n");
  absl::StrAppend(&md,
                  "| method | bundle | test accuracy | paper | test return "
                  "rel. error | paper | held-out demos: accuracy | rel. "
                  "error |\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& e : all) {
    const auto& m = e.bundle->manifest();
    const PaperRow paper = PaperRowFor(paper_numbers, env_id, m.encoder());
    absl::StrAppend(
        &md,
        absl::StrFormat(
            "| %s | %s/%d | %s (n=%d) | %s | %s | %s | %s (n=%d) "
            "| %s |\n",
            MethodName(m.encoder()), m.name(), m.version(),
            Pct(e.eval.accuracy), e.eval.test_trajectories,
            PaperPct(paper.accuracy), Pct(e.eval.regression_rel_error),
            PaperPct(paper.rel_error), Pct(e.eval.demo_accuracy),
            e.eval.demo_trajectories, Pct(e.eval.demo_regression_rel_error)));
  }
  absl::StrAppend(
      &md, absl::StrFormat(
               "\nReference for the regression error: answering each test "
               "episode with the mean training return of its true level gives "
               "%s relative error: the spread of this dataset's level bands. "
               "For the paper's datasets (docs/method.md section 2: mean and "
               "std per "
               "level, E|x - mean| = 0.8 std for a normal) it is about %s.\n",
               Pct(all.front().eval.level_mean_rel_error),
               PaperLevelMeanReference(paper_numbers)));
  absl::StrAppend(&md,
                  "\nCollapse check (raw embeddings of the training "
                  "episodes; the paper finds skill pooling collapsed to "
                  "~0.83-0.88 in every dimension):\n\n| method | dims | "
                  "per-dimension std min / median / max | per-dimension "
                  "mean min / max |\n|---|---|---|---|\n");
  for (const auto& e : all) {
    auto s = e.eval.spread_std;
    std::sort(s.begin(), s.end());
    const auto [lo, hi] = std::minmax_element(e.eval.spread_mean.begin(),
                                              e.eval.spread_mean.end());
    absl::StrAppend(
        &md,
        absl::StrFormat("| %s | %d | %.3g / %.3g / %.3g | %.3g / %.3g |\n",
                        MethodName(e.bundle->manifest().encoder()), s.size(),
                        s.front(), s[s.size() / 2], s.back(), *lo, *hi));
  }
  absl::StrAppend(&md,
                  "\nW2 distance between sets of 10 z-scored embeddings "
                  "(rows: held-out demonstrations of a level; columns: "
                  "test episodes of a level):\n\n");
  for (const auto& e : all) {
    absl::StrAppend(&md, "*", MethodName(e.bundle->manifest().encoder()),
                    "*\n\n| |");
    for (const auto& n : ds.attrs.level_names)
      absl::StrAppend(&md, " ", n, " test |");
    absl::StrAppend(&md, "\n|---|");
    for (size_t i = 0; i < ds.attrs.level_names.size(); ++i)
      absl::StrAppend(&md, "---|");
    absl::StrAppend(&md, "\n");
    for (size_t a = 0; a < e.eval.wasserstein.size(); ++a) {
      absl::StrAppend(&md, "| ", ds.attrs.level_names[a], " demos |");
      for (double w : e.eval.wasserstein[a])
        absl::StrAppend(&md, absl::StrFormat(" %.2f |", w));
      absl::StrAppend(&md, "\n");
    }
    absl::StrAppend(&md, "\n");
  }
  absl::StrAppend(&md, "Figures:");
  for (const auto& e : all) {
    const std::string n = MethodName(e.bundle->manifest().encoder());
    if (!e.eval.tsne.empty())
      absl::StrAppend(&md, " [", n, " t-SNE](", figures_rel, "/", e.name,
                      "_tsne.svg),");
    absl::StrAppend(&md, " [", n, " PCA](", figures_rel, "/", e.name,
                    "_pca.svg), [", n, " W2](", figures_rel, "/", e.name,
                    "_wasserstein.svg);");
  }
  absl::StrAppend(&md,
                  "\n\nWall time per stage (training, this machine) and "
                  "of embedding the whole dataset through the bundle:\n\n"
                  "| method | stages | embed dataset |\n|---|---|---|\n");
  for (const auto& e : all) {
    std::vector<std::string> stages;
    for (const auto& [stage, sec] :
         e.bundle->manifest().provenance().stage_seconds()) {
      stages.push_back(absl::StrFormat("%s %.0f s", stage, sec));
    }
    std::sort(stages.begin(), stages.end());
    absl::StrAppend(
        &md,
        absl::StrFormat("| %s | %s | %.1f s (%.1f ms / trajectory) |\n",
                        MethodName(e.bundle->manifest().encoder()),
                        absl::StrJoin(stages, ", "), e.embeddings.seconds,
                        1e3 * e.embeddings.seconds /
                            std::max<size_t>(1, e.embeddings.episodes.size())));
  }
  return md;
}

absl::StatusOr<EvaluatedBundle> EvaluateLatestBundle(
    const std::vector<std::string>& roots, const std::string& name,
    const TrajectoryDataset& ds, int batch_size,
    const EvaluationOptions& options) {
  EvaluatedBundle e;
  e.name = name;
  for (const std::string& root : roots) {
    auto folders =
        ListVersionFolders((std::filesystem::path(root) / name).string());
    if (folders.ok() && !folders->empty()) {
      e.dir = folders->back().path;
      break;
    }
  }
  if (e.dir.empty()) {
    return absl::NotFoundError(absl::StrCat("no bundle <root>/", name,
                                            "/<version> under ",
                                            absl::StrJoin(roots, " or ")));
  }
  VTE_ASSIGN_OR_RETURN(e.bundle, LoadBundle(e.dir));
  if (e.bundle->manifest().env_id() != ds.attrs.env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(e.dir, " is for ", e.bundle->manifest().env_id(),
                     ", the dataset for ", ds.attrs.env_id));
  }
  ProgressLine progress(absl::StrCat("embed ", e.name), ds.num_episodes());
  auto emb = EmbedDataset(*e.bundle, ds, batch_size,
                          [&](int done, int) { progress.Update(done); });
  progress.Finish();
  if (!emb.ok()) {
    return absl::Status(emb.status().code(),
                        absl::StrCat(e.dir, ": ", emb.status().message()));
  }
  e.embeddings = *std::move(emb);
  auto ev = EvaluateBundle(*e.bundle, ds, e.embeddings, options);
  if (!ev.ok()) {
    return absl::Status(ev.status().code(),
                        absl::StrCat(e.dir, ": ", ev.status().message()));
  }
  e.eval = *std::move(ev);
  return e;
}

std::vector<std::string> DefaultEvaluationNames(const std::string& short_name) {
  std::vector<std::string> names = {short_name};
  for (const char* suffix :
       {"-vte-mlp", "-skill-pooling", "-gcpc", "-gcpc-nr"}) {
    names.push_back(short_name + suffix);
  }
  return names;
}

absl::StatusOr<std::vector<EvaluatedBundle>> WriteEvaluationReport(
    const EvaluationReportOptions& o, const TrajectoryDataset& ds,
    const vte::v1::PaperNumbers& paper_numbers,
    const std::function<void(const EvaluatedBundle&)>& on_bundle) {
  if (ds.attrs.env_id != o.env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(o.dataset_path, " is for ", ds.attrs.env_id));
  }
  std::error_code ec;
  fs::create_directories(o.figures, ec);
  std::vector<EvaluatedBundle> all;
  for (const std::string& name : o.names) {
    auto e =
        EvaluateLatestBundle(o.roots, name, ds, o.batch_size, o.evaluation);
    if (absl::IsNotFound(e.status())) {
      std::cerr << "eval: " << e.status().message() << ", skipped\n";
      continue;
    }
    VTE_RETURN_IF_ERROR(e.status());
    VTE_RETURN_IF_ERROR(WriteEvaluationFigures(*e, ds, o.figures));
    if (on_bundle) on_bundle(*e);
    all.push_back(*std::move(e));
  }
  if (all.empty()) return absl::InvalidArgumentError("no bundle to evaluate");
  uint64_t digest = 0;
  if (auto d = FileFnv1a64(o.dataset_path); d.ok()) digest = *d;
  const std::string figures_rel =
      fs::relative(o.figures, fs::path(o.report).parent_path(), ec).string();
  VTE_RETURN_IF_ERROR(ReplaceReportSection(
      o.report, absl::StrCat("eval ", ShortEnvName(o.env_id)),
      EvaluationSection(o.env_id, o.command, o.dataset_path, digest, all,
                        figures_rel.empty() ? o.figures : figures_rel, ds,
                        paper_numbers)));
  return all;
}

}  // namespace vte
