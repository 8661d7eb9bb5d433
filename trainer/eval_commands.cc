// vte-trainer eval: evaluates an environment's exported bundles (VTE from
// the model repository, the baselines from artifacts/baselines, whichever
// exist) on its dataset through the served Bundle interface, writes the figures
// and replaces the environment's section of the results report (between its
// begin/end markers; appended if absent).
#include <filesystem>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/report/evaluation_report.h"
#include "vte/report/paper_numbers.h"
#include "vte/report/report_section.h"
#include "vte/serving/servable.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"

namespace vte::trainer {
namespace {

namespace fs = std::filesystem;

constexpr char kCommand[] = "eval";

}  // namespace

int Eval(const Args& args) {
  std::string env, dataset_path,
      models_root = kModelRepositoryDir, baselines_root = kBaselinesDir, names,
      report, figures = "docs/figures", paper_path = kPaperNumbersPath;
  int64_t seed = 1, batch = 32;
  FlagSet flags;
  flags.String("env", &env,
               "a task id or alias (Hopper-v4, hopper, ...), or custom/<name>");
  flags.String("dataset", &dataset_path,
               "trajectory dataset; empty: data/<env>.h5");
  flags.String("models", &models_root,
               "model repository root, where each name is looked up first");
  flags.String("baselines", &baselines_root,
               "baselines root, where a name the model repository lacks is "
               "looked up");
  flags.String("names", &names,
               "comma-separated model names to evaluate, newest version of "
               "each; empty: <env>,<env>-vte-mlp,<env>-skill-pooling,"
               "<env>-gcpc,<env>-gcpc-nr (missing ones are skipped)");
  flags.String("report", &report,
               "markdown file whose section for the env is replaced; empty: "
               "docs/results/<env>.md");
  flags.String("figures", &figures, "folder for the SVG figures");
  flags.String("paper_numbers", &paper_path,
               "the paper's figures shown beside ours");
  flags.Int("seed", &seed, "t-SNE initialisation and set sampling");
  flags.Int("batch", &batch, "trajectories per Embed call");
  if (int rc = ParseCommandFlags("vte-trainer eval",
                                 "--env ENV [--dataset FILE] [--models DIR] "
                                 "[--baselines DIR] [--report FILE] "
                                 "[--figures DIR]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  auto env_id = DatasetTaskId(env);
  if (!env_id.ok()) {
    return Fail(kCommand, Prefixed("--env ", env_id.status()), kExitBadInput);
  }
  const std::string short_name = ShortEnvName(*env_id);
  EvaluationReportOptions o;
  o.env_id = *env_id;
  o.dataset_path =
      dataset_path.empty() ? "data/" + short_name + ".h5" : dataset_path;
  o.roots = {models_root, baselines_root};
  o.names = names.empty() ? DefaultEvaluationNames(short_name)
                          : absl::StrSplit(names, ',', absl::SkipEmpty());
  o.report = report.empty() ? "docs/results/" + short_name + ".md" : report;
  o.figures = figures;
  o.command = absl::StrCat("vte-trainer eval ", absl::StrJoin(args, " "));
  o.batch_size = static_cast<int>(batch);
  o.evaluation.seed = static_cast<uint64_t>(seed);
  auto ds = ReadDataset(o.dataset_path);
  if (!ds.ok()) return Fail(kCommand, ds.status(), kExitBadInput);
  auto paper = ReadPaperNumbers(paper_path);
  if (!paper.ok()) return Fail(kCommand, paper.status(), kExitBadInput);
  auto all =
      WriteEvaluationReport(o, *ds, *paper, [](const EvaluatedBundle& e) {
        std::cout << absl::StrFormat(
            "%-22s test accuracy %6.2f%%  return rel. error %5.2f%%  demos "
            "%6.2f%% / %5.2f%%\n",
            absl::StrCat(e.name, "/", e.bundle->manifest().version()),
            100 * e.eval.accuracy, 100 * e.eval.regression_rel_error,
            100 * e.eval.demo_accuracy, 100 * e.eval.demo_regression_rel_error);
      });
  if (!all.ok()) return Fail(kCommand, all.status());
  std::cout << "wrote " << o.report << " (section \"eval " << short_name
            << "\") and " << figures << "/*.svg\n";
  return 0;
}

}  // namespace vte::trainer
