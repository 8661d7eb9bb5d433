// vte-trainer gcpc: train the GCPC baseline (or GCPC-NR with --no-return)
// and its behaviour-cloned conditional policy on a dataset. The run folder
// feeds `vte-trainer heads --vte <out>` like a VTE run, and
// `vte-trainer pipeline --baseline gcpc|gcpc-nr` runs both and exports the
// bundle.
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/env/tasks.h"
#include "vte/models/gcpc_training.h"
#include "vte/util/cli.h"
#include "vte/util/proto_text.h"
#include "vte/v1/gcpc_config.pb.h"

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
  flags.Require("out");
  if (int rc = ParseCommandFlags("vte-trainer gcpc",
                                 "--env ENV --out DIR [--no-return] "
                                 "[--config FILE] [--dataset FILE] [--resume]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  auto env_id = CanonicalEnvId(env);
  if (!env_id.ok()) {
    return Fail(kCommand, Prefixed("--env ", env_id.status()), kExitBadInput);
  }
  const std::string name = ShortEnvName(*env_id);
  if (config_path.empty())
    config_path = absl::StrCat("configs/gcpc_", name, ".pbtxt");
  if (dataset_path.empty()) dataset_path = absl::StrCat("data/", name, ".h5");

  GcpcTrainingInputs in;
  auto config = ReadTextProto<vte::v1::GcpcRunConfig>(config_path);
  if (!config.ok()) return Fail(kCommand, config.status(), kExitBadInput);
  in.config = *config;
  auto config_env = CanonicalEnvId(in.config.env());
  if (!config_env.ok() || *config_env != *env_id) {
    return Fail(kCommand, absl::InvalidArgumentError(absl::StrCat(
                              config_path, ": GcpcRunConfig.env \"",
                              in.config.env(), "\" is not --env ", *env_id)));
  }
  auto* gc = in.config.mutable_gcpc();
  gc->set_use_return(!no_return);
  if (epochs > 0) gc->set_epochs(static_cast<int>(epochs));
  if (auto s = ValidateGcpcConfig(*gc); !s.ok()) {
    return Fail(kCommand, Prefixed(config_path + ": ", s), kExitBadInput);
  }
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail(kCommand, data.status(), kExitBadInput);
  if (data->attrs.env_id != *env_id) {
    return Fail(kCommand, absl::InvalidArgumentError(absl::StrCat(
                              dataset_path, " is for ", data->attrs.env_id,
                              ", not ", *env_id)));
  }
  in.dataset = &*data;
  in.dataset_path = dataset_path;

  GcpcRunOptions options;
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after_epochs = static_cast<int>(stop_after);
  options.progress = !quiet;
  options.command_line =
      absl::StrCat("vte-trainer gcpc ", absl::StrJoin(args, " "));
  if (auto s = TrainGcpc(in, options); !s.ok())
    return Fail(kCommand, s, kExitFailed);
  return 0;
}

}  // namespace vte::trainer
