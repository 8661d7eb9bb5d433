// vte-trainer vte: train the VTE encoder (stage 2) on the frozen LOVE
// extractor's skill logits, or the VTE-MLP baseline on (x, a).
// vte-trainer heads: train and evaluate the downstream heads on a VTE run's
// embeddings (or on its skill-pooling baseline embeddings).
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "trainer/stage_summaries.h"
#include "vte/models/pipeline_stages.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int Vte(const Args& args) {
  std::string config_path, dataset_path, love_path, out_dir, baseline;
  bool resume = false, quiet = false;
  int stop_after = -1, epochs = 0;
  FlagSet flags;
  flags.String("config", &config_path,
               "PipelineConfig text proto (configs/pipeline_<env>.pbtxt)");
  flags.String("dataset", &dataset_path, "trajectory dataset (data/<env>.h5)");
  flags.String("love", &love_path,
               "the trained extractor: runs/love_<env>/love.pt or its folder "
               "(not with --baseline vte-mlp)");
  flags.String("out", &out_dir,
               "output folder (vte.pt, model.pbtxt, embeddings, logs, "
               "checkpoints)");
  flags.String("baseline", &baseline,
               "\"vte-mlp\": MLP(x, a) features instead of the skill logits");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.Int("stop_after", &stop_after,
            "stop after this many epochs in this process (-1: run to the end)");
  flags.Int("epochs", &epochs, "override vte.epochs (0: keep)");
  flags.Bool("quiet", &quiet, "no progress line");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("config", "dataset", "out");
  if (int rc = ParseCommandFlags("vte-trainer vte",
                                 "--config FILE --dataset FILE --love "
                                 "FILE --out DIR [--resume] [--baseline "
                                 "vte-mlp]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  if (!baseline.empty() && baseline != "vte-mlp") {
    return Fail("vte", absl::InvalidArgumentError(absl::StrCat(
                           "--baseline must be vte-mlp, got ", baseline)));
  }
  if (baseline.empty() && love_path.empty()) {
    return Fail("vte", absl::InvalidArgumentError(
                           "--love is required (without --baseline vte-mlp)"));
  }
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail("vte", distributed.status());
  StageOptions options;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after = stop_after;
  options.epochs = epochs;
  options.progress = !quiet;
  options.distributed = *distributed;
  options.command_line =
      absl::StrCat("vte-trainer vte ", absl::StrJoin(args, " "));
  if (auto s = RunVteStage(config_path, dataset_path,
                           baseline.empty() ? love_path : "", options);
      !s.ok()) {
    return Fail("vte", s);
  }
  return 0;
}

int Heads(const Args& args) {
  std::string config_path, dataset_path, vte_dir, out_dir, encoder = "vte";
  FlagSet flags;
  flags.String("config", &config_path,
               "PipelineConfig text proto (its heads section is read)");
  flags.String("dataset", &dataset_path,
               "the trajectory dataset the VTE run embedded (level names, "
               "checks)");
  flags.String("vte", &vte_dir,
               "a finished vte-trainer vte (or gcpc) output folder");
  flags.String("out", &out_dir,
               "output folder (classifier.pt, regressor.pt, heads.pbtxt, "
               "logs)");
  flags.String("encoder", &encoder,
               "\"vte\" (posterior means) or \"skill-pooling\" (mean skill "
               "logits, needs a LOVE-fed run)");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("config", "dataset", "vte", "out");
  if (int rc = ParseCommandFlags("vte-trainer heads",
                                 "--config FILE --dataset FILE --vte DIR "
                                 "--out DIR [--encoder skill-pooling]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  if (encoder != "vte" && encoder != "skill-pooling") {
    return Fail("heads", absl::InvalidArgumentError(
                             "--encoder must be vte or skill-pooling"));
  }
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail("heads", distributed.status());
  auto heads = RunHeadsStage(config_path, dataset_path, vte_dir,
                             encoder == "skill-pooling", out_dir, *distributed);
  if (!heads.ok()) return Fail("heads", heads.status());
  if (distributed->rank == 0) PrintHeadsSummary(*heads);
  return 0;
}

}  // namespace vte::trainer
