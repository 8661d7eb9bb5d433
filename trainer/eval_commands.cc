// vte-trainer eval: evaluates an environment's exported bundles (VTE and the
// baselines, whichever exist) on its dataset through the served Bundle
// interface, writes the figures and replaces the environment's section of
// the results report (between its begin/end markers; appended if absent).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "trainer/commands.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/plot/plot.h"
#include "vte/report/report_section.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/version_folders.h"

namespace vte::trainer {
namespace {

namespace fs = std::filesystem;
using vte::v1::ModelManifest;

// docs/method.md section 7.
struct PaperRow {
  double accuracy = -1, rel_error = -1;  // -1: not reported
};
PaperRow PaperNumbers(const std::string& env_id, ModelManifest::Encoder enc) {
  const int e = env_id == "Hopper-v4" ? 0 : env_id == "Walker2d-v4" ? 1 : 2;
  switch (enc) {
    case ModelManifest::VTE:
      return {100, std::vector<double>{3.1, 0.7, 0.8}[e]};
    case ModelManifest::VTE_MLP:
      return {100, std::vector<double>{2.7, 0.8, 0.7}[e]};
    case ModelManifest::GCPC_NR:
      return {std::vector<double>{34.2, 34.2, 32.9}[e],
              std::vector<double>{3.8, 0.7, 0.9}[e]};
    default:
      return {};
  }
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

// The newest version folder of models_root/name ("" if none).
std::string LatestVersionDir(const std::string& models_root,
                             const std::string& name) {
  auto folders = ListVersionFolders((fs::path(models_root) / name).string());
  return folders.ok() && !folders->empty() ? folders->back().path : "";
}

std::string Pct(double v) { return absl::StrFormat("%.1f %%", 100 * v); }
std::string PaperPct(double v) {
  return v < 0 ? "-" : absl::StrFormat("%.1f %%", v);
}

struct Evaluated {
  std::string name;
  std::string dir;
  std::unique_ptr<Bundle> bundle;
  DatasetEmbeddings embeddings;
  BundleEvaluation eval;
};

absl::Status WriteFigures(const Evaluated& e, const TrajectoryDataset& ds,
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

std::string Section(const std::string& env_id, const std::string& command,
                    const std::string& dataset_path, uint64_t dataset_digest,
                    const std::vector<Evaluated>& all,
                    const std::string& figures_rel,
                    const TrajectoryDataset& ds) {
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
    const PaperRow paper = PaperNumbers(env_id, m.encoder());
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
               "level, E|x - mean| = 0.8 std for a normal) it is about 1.9 / "
               "0.8 / 0.8 %% for Hopper / Walker2d / HalfCheetah, where the "
               "paper's regression errors (3.1 / 0.7 / 0.8 %%) sit.\n",
               Pct(all.front().eval.level_mean_rel_error)));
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

}  // namespace

int Eval(const Args& args) {
  std::string env, dataset_path, models_root = "models", names, report,
                                 figures = "docs/figures";
  int64_t seed = 1, batch = 32;
  FlagSet flags;
  flags.String("env", &env,
               "Hopper-v4, Walker2d-v4, HalfCheetah-v4 (or alias)");
  flags.String("dataset", &dataset_path,
               "trajectory dataset; empty: data/<env>.h5");
  flags.String("models", &models_root, "model repository root");
  flags.String("names", &names,
               "comma-separated model names to evaluate, newest version of "
               "each; empty: <env>,<env>-vte-mlp,<env>-skill-pooling,"
               "<env>-gcpc,<env>-gcpc-nr (missing ones are skipped)");
  flags.String("report", &report,
               "markdown file whose section for the env is replaced; empty: "
               "docs/results/<env>.md");
  flags.String("figures", &figures, "folder for the SVG figures");
  flags.Int("seed", &seed, "t-SNE initialisation and set sampling");
  flags.Int("batch", &batch, "trajectories per Embed call");
  if (int rc = ParseCommandFlags("vte-trainer eval",
                                 "--env ENV [--dataset FILE] [--models DIR] "
                                 "[--report FILE] [--figures DIR]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  auto env_id = CanonicalEnvId(env);
  if (!env_id.ok()) {
    std::cerr << "vte-trainer eval: --env " << env_id.status().message()
              << "\n";
    return 2;
  }
  std::string short_name = *env_id == "Hopper-v4"     ? "hopper"
                           : *env_id == "Walker2d-v4" ? "walker2d"
                                                      : "halfcheetah";
  if (dataset_path.empty()) dataset_path = "data/" + short_name + ".h5";
  if (report.empty()) report = "docs/results/" + short_name + ".md";
  if (names.empty()) {
    names = absl::StrCat(short_name, ",", short_name, "-vte-mlp,", short_name,
                         "-skill-pooling,", short_name, "-gcpc,", short_name,
                         "-gcpc-nr");
  }
  auto ds = ReadDataset(dataset_path);
  if (!ds.ok()) {
    std::cerr << "vte-trainer eval: " << ds.status().message() << "\n";
    return 2;
  }
  if (ds->attrs.env_id != *env_id) {
    std::cerr << "vte-trainer eval: " << dataset_path << " is for "
              << ds->attrs.env_id << "\n";
    return 2;
  }
  std::error_code ec;
  fs::create_directories(figures, ec);

  std::vector<Evaluated> all;
  for (absl::string_view n : absl::StrSplit(names, ',', absl::SkipEmpty())) {
    Evaluated e;
    e.name = std::string(n);
    e.dir = LatestVersionDir(models_root, e.name);
    if (e.dir.empty()) {
      std::cerr << "eval: no bundle " << models_root << "/" << e.name
                << "/<version>, skipped\n";
      continue;
    }
    auto b = LoadBundle(e.dir);
    if (!b.ok()) {
      std::cerr << "vte-trainer eval: " << b.status().message() << "\n";
      return 1;
    }
    e.bundle = std::move(*b);
    if (e.bundle->manifest().env_id() != *env_id) {
      std::cerr << "vte-trainer eval: " << e.dir << " is for "
                << e.bundle->manifest().env_id() << "\n";
      return 2;
    }
    ProgressLine progress(absl::StrCat("embed ", e.name), ds->num_episodes());
    auto emb = EmbedDataset(*e.bundle, *ds, static_cast<int>(batch),
                            [&](int done, int) { progress.Update(done); });
    progress.Finish();
    if (!emb.ok()) {
      std::cerr << "vte-trainer eval: " << e.dir << ": "
                << emb.status().message() << "\n";
      return 1;
    }
    e.embeddings = std::move(*emb);
    EvaluationOptions options;
    options.seed = static_cast<uint64_t>(seed);
    auto ev = EvaluateBundle(*e.bundle, *ds, e.embeddings, options);
    if (!ev.ok()) {
      std::cerr << "vte-trainer eval: " << e.dir << ": "
                << ev.status().message() << "\n";
      return 1;
    }
    e.eval = std::move(*ev);
    if (auto s = WriteFigures(e, *ds, figures); !s.ok()) {
      std::cerr << "vte-trainer eval: " << s.message() << "\n";
      return 1;
    }
    std::cout << absl::StrFormat(
        "%-22s test accuracy %6.2f%%  return rel. error %5.2f%%  demos "
        "%6.2f%% / %5.2f%%\n",
        absl::StrCat(e.name, "/", e.bundle->manifest().version()),
        100 * e.eval.accuracy, 100 * e.eval.regression_rel_error,
        100 * e.eval.demo_accuracy, 100 * e.eval.demo_regression_rel_error);
    all.push_back(std::move(e));
  }
  if (all.empty()) {
    std::cerr << "vte-trainer eval: no bundle to evaluate\n";
    return 2;
  }
  uint64_t digest = 0;
  if (auto d = FileFnv1a64(dataset_path); d.ok()) digest = *d;
  const std::string figures_rel =
      fs::relative(figures, fs::path(report).parent_path(), ec).string();
  const std::string command =
      absl::StrCat("vte-trainer eval ", absl::StrJoin(args, " "));
  if (auto s = ReplaceReportSection(
          report, absl::StrCat("eval ", short_name),
          Section(*env_id, command, dataset_path, digest, all,
                  figures_rel.empty() ? figures : figures_rel, *ds));
      !s.ok()) {
    std::cerr << "vte-trainer eval: " << s.message() << "\n";
    return 1;
  }
  std::cout << "wrote " << report << " (section \"eval " << short_name
            << "\") and " << figures << "/*.svg\n";
  return 0;
}

}  // namespace vte::trainer
