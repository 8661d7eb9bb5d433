// vte-trainer gcpc: train the GCPC baseline (or GCPC-NR with --no-return)
// and its behaviour-cloned conditional policy on a dataset. The run folder
// feeds `vte-trainer heads --vte <out>` like a VTE run, and
// `vte-trainer pipeline --baseline gcpc|gcpc-nr` runs both and exports the
// bundle.
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/env/tasks.h"
#include "vte/models/pipeline_stages.h"
#include "vte/util/cli.h"

namespace vte::trainer {
namespace {

constexpr char kCommand[] = "gcpc";

}  // namespace

int Gcpc(const Args& args) {
  std::string env, config_path, dataset_path, out_dir;
  bool no_return = false, resume = false, quiet = false;
  int64_t stop_after = -1, epochs = 0;
  FlagSet flags;
  flags.String("env", &env,
               "Hopper-v4, Walker2d-v4, HalfCheetah-v4 (or alias)");
  flags.String("config", &config_path,
               "GcpcRunConfig; empty: configs/gcpc_<env>.pbtxt (the CPU "
               "budget; configs/gcpc_<env>_paper.pbtxt has the paper's sizes)");
  flags.String("dataset", &dataset_path,
               "trajectory dataset; empty: data/<env>.h5");
  flags.String("out", &out_dir,
               "output folder (gcpc.pt, policy.pt, model.pbtxt, embeddings, "
               "logs, checkpoints)");
  flags.Bool("no-return", &no_return,
             "GCPC-NR: the goal token's return input is zero");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.Int("stop_after", &stop_after,
            "stop after this many epochs in this process (-1: run to the end)");
  flags.Int("epochs", &epochs, "override gcpc.epochs (0: keep)");
  flags.Bool("quiet", &quiet, "no progress line");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("out");
  if (int rc = ParseCommandFlags("vte-trainer gcpc",
                                 "--env ENV --out DIR [--no-return] "
                                 "[--config FILE] [--dataset FILE] [--resume]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  auto env_id = DatasetTaskId(env);
  if (!env_id.ok()) {
    return Fail(kCommand, Prefixed("--env ", env_id.status()), kExitBadInput);
  }
  const std::string name = ShortEnvName(*env_id);
  if (config_path.empty())
    config_path = absl::StrCat("configs/gcpc_", name, ".pbtxt");
  if (dataset_path.empty()) dataset_path = absl::StrCat("data/", name, ".h5");

  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail(kCommand, distributed.status());
  StageOptions options;
  options.distributed = *distributed;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after = stop_after;
  options.epochs = static_cast<int>(epochs);
  options.progress = !quiet;
  options.command_line =
      absl::StrCat("vte-trainer gcpc ", absl::StrJoin(args, " "));
  if (auto s =
          RunGcpcStage(*env_id, config_path, dataset_path, !no_return, options);
      !s.ok()) {
    return Fail(kCommand, s);
  }
  return 0;
}

}  // namespace vte::trainer
