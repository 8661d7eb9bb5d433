// vte-trainer love: train the LOVE skill extractor (stage 1) on a dataset.
#include <iostream>

#include "absl/strings/str_format.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/models/love_training.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"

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
  flags.Require("config", "dataset", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer love",
          "--config FILE --dataset FILE --out DIR [--resume]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto config = ReadTextProto<vte::v1::PipelineConfig>(config_path);
  if (!config.ok()) return Fail("love", config.status(), kExitBadInput);
  if (epochs > 0) config->mutable_love()->set_epochs(epochs);
  if (auto s = ValidateLoveStage(*config); !s.ok())
    return Fail("love", Prefixed(config_path + ": ", s), kExitBadInput);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail("love", data.status(), kExitBadInput);

  LoveRunOptions options;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after_steps = stop_after;
  options.progress = !quiet;
  options.dataset_path = dataset_path;
  auto result = TrainLove(*data, *config, options);
  if (!result.ok()) return Fail("love", result.status(), kExitFailed);
  std::cout << absl::StrFormat(
      "%d training / %d held-out trajectories, %lld of %lld steps (%lld per "
      "epoch), %.1f s per "
      "epoch\n",
      result->train_trajectories, result->heldout_trajectories,
      static_cast<long long>(result->steps),
      static_cast<long long>(result->total_steps),
      static_cast<long long>(result->steps_per_epoch),
      result->seconds_per_epoch);
  if (result->best_step >= 0) {
    std::cout << absl::StrFormat(
        "%s: step %lld, held-out %s %.4f%s\n", result->model_path,
        static_cast<long long>(result->best_step),
        result->selection_is_clustering ? "clustering error" : "negative ELBO",
        result->best_selection, result->stopped_early ? " (early stop)" : "");
  }
  return 0;
}

}  // namespace vte::trainer
