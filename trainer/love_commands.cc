// vte-trainer love: train the LOVE skill extractor (stage 1) on a dataset.
#include "trainer/commands.h"
#include "trainer/common.h"
#include "trainer/stage_summaries.h"
#include "vte/models/pipeline_stages.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int Love(const Args& args) {
  std::string config_path, dataset_path, out_dir;
  bool resume = false, quiet = false;
  int64_t stop_after = -1;
  int epochs = 0;
  FlagSet flags;
  flags.String("config", &config_path,
               "PipelineConfig text proto (configs/pipeline_<env>.pbtxt)");
  flags.String("dataset", &dataset_path, "trajectory dataset (data/<env>.h5)");
  flags.String("out", &out_dir,
               "output folder (love.pt, manifest, logs, plots, checkpoints)");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.Int("stop_after", &stop_after,
            "stop after this many steps in this process (-1: run to the end)");
  flags.Int("epochs", &epochs, "override love.epochs (0: keep)");
  flags.Bool("quiet", &quiet, "no progress line");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("config", "dataset", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer love",
          "--config FILE --dataset FILE --out DIR [--resume]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail("love", distributed.status());
  StageOptions options;
  options.distributed = *distributed;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after = stop_after;
  options.epochs = epochs;
  options.progress = !quiet;
  auto result = RunLoveStage(config_path, dataset_path, options);
  if (!result.ok()) return Fail("love", result.status());
  if (distributed->rank == 0) PrintLoveSummary(*result);
  return 0;
}

}  // namespace vte::trainer
