// vte-trainer sac: train a SAC data policy.
#include <iostream>

#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/dist/process_group.h"
#include "vte/rl/sac_training.h"
#include "vte/util/cli.h"

namespace vte::trainer {

int Sac(const Args& args) {
  std::string config_path, out_dir, warm_start;
  bool resume = false;
  int64_t stop_after = -1, total_steps = 0;
  FlagSet flags;
  flags.String("config", &config_path,
               "SacConfig text proto (configs/sac_<env>.pbtxt)");
  flags.String("out", &out_dir,
               "output folder (checkpoints, actors, eval.csv, curves)");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.Int("stop_after", &stop_after,
            "stop after this many steps in this process (-1: run to the end)");
  flags.String("warm_start", &warm_start,
               "milestone folder to continue from when --out has no "
               "checkpoint (the one `vte-trainer milestone restore --kind "
               "sac` prints)");
  flags.Int("total_steps", &total_steps,
            "override the config's total_steps (0: keep)");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("config", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer sac", "--config FILE --out DIR [--resume]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto config = ReadSacConfig(config_path);
  if (!config.ok()) return Fail("sac", config.status(), kExitBadInput);
  if (total_steps > 0)
    config->mutable_off_policy()->set_total_steps(total_steps);
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail("sac", distributed.status());
  // the ranks must train the same config (as resolved) from the same start
  auto group = JoinRun(*distributed, &*config, {}, {warm_start});
  if (!group.ok()) return Fail("sac", group.status());
  SacRunOptions options;
  options.group = group->get();
  options.progress = *group == nullptr || (*group)->is_root();
  options.out_dir = out_dir;
  options.resume = resume;
  options.stop_after_steps = stop_after;
  options.warm_start_dir = warm_start;
  if (auto s = TrainSac(*config, options); !s.ok())
    return Fail("sac", s, kExitFailed);
  return 0;
}

}  // namespace vte::trainer
