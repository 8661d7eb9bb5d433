// vte-trainer bc-policy: a new version of a bundle whose Act is a policy
// behaviour-cloned on the bundle's frozen embeddings (instead of the VTE
// decoder trained jointly with the encoder); or, with --conditioning
// one_hot_level, Known-Abl by the same learner as a run folder for
// imitation-eval --run.
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/export/bc_policy_export.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/conditioning_table.h"
#include "vte/util/cli.h"
#include "vte/util/version_folders.h"

namespace vte::trainer {
namespace {

constexpr char kCommand[] = "bc-policy";

}  // namespace

int BcPolicy(const Args& args) {
  BcPolicyExportOptions o;
  std::string dataset_path;
  std::string conditioning = "embedding";
  int64_t steps = o.policy.steps, seed = 1, select_every = 0,
          validation_demos = 0;
  FlagSet flags;
  flags.String("bundle", &o.bundle_dir,
               "the model version folder to start from");
  flags.String("dataset", &dataset_path, "the bundle's training dataset");
  flags.String("out_root", &o.models_root,
               "root for the new version; empty: the one holding --bundle "
               "(models/ or artifacts/baselines/)");
  flags.String("name", &o.name, "model name (default: the bundle's)");
  flags.String("work_dir", &o.work_dir,
               "folder for policy.pt, policy.csv and its curve");
  flags.Int("steps", &steps, "behaviour-cloning steps (batch 256)");
  flags.Int("seed", &seed, "seed of the policy's initialisation and batches");
  flags.Int("validation_demos", &validation_demos,
            "model selection: hold this many training episodes per level out "
            "of the cloning as validation demonstrations and keep the weights "
            "whose closed-loop imitation error on them is lowest (0: keep the "
            "last weights)");
  flags.Int("select_every", &select_every,
            "with --validation_demos: score the policy every this many steps "
            "(default: once, after the last)");
  flags.String("conditioning", &conditioning,
               "\"embedding\" (a new bundle version) or \"one_hot_level\" "
               "(Known-Abl: a run folder in --work_dir, no export)");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("bundle", "dataset", "work_dir");
  if (int rc = ParseCommandFlags(
          "vte-trainer bc-policy",
          "--bundle DIR --dataset FILE --work_dir DIR [--out_root DIR] "
          "[--conditioning embedding|one_hot_level]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  if (steps <= 0) {
    return Fail(kCommand,
                absl::InvalidArgumentError("--steps must be positive"));
  }
  if (validation_demos < 0 || select_every < 0 ||
      (select_every > 0 && validation_demos == 0)) {
    return Fail(kCommand,
                absl::InvalidArgumentError(
                    "--validation_demos and --select_every must be >= 0, and "
                    "--select_every needs --validation_demos"));
  }
  auto kind = ParseActConditioning(conditioning);
  if (!kind.ok()) return Fail(kCommand, kind.status());
  if (o.models_root.empty()) o.models_root = RepositoryOfVersion(o.bundle_dir);
  SetComputeThreads(1);
  auto ds = ReadDataset(dataset_path);
  if (!ds.ok()) return Fail(kCommand, ds.status(), kExitBadInput);
  o.dataset_path = dataset_path;
  o.policy.steps = steps;
  o.policy.seed = static_cast<uint64_t>(seed);
  o.policy.select_every = select_every;
  o.validation_demos_per_level = static_cast<int>(validation_demos);
  o.policy.label = *kind == v1::ModelManifest::ONE_HOT_LEVEL
                       ? absl::StrCat("Known-Abl (", dataset_path, ")")
                       : o.bundle_dir;
  o.policy.progress = true;
  o.command_line =
      absl::StrCat("vte-trainer bc-policy ", absl::StrJoin(args, " "));
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail(kCommand, distributed.status());
  // the ranks must clone from the same bundle, data and flags
  auto group = JoinRun(*distributed, nullptr,
                       {dataset_path, o.bundle_dir + "/manifest.pbtxt"},
                       {absl::StrCat(steps, " ", seed, " ", select_every, " ",
                                     validation_demos, " ", conditioning)});
  if (!group.ok()) return Fail(kCommand, group.status());
  const bool root = *group == nullptr || (*group)->is_root();
  o.policy.group = group->get();
  o.policy.progress = root;
  if (*kind == v1::ModelManifest::ONE_HOT_LEVEL) {
    if (auto s = TrainKnownLevelBcPolicy(o, *ds); !s.ok())
      return Fail(kCommand, s, kExitFailed);
    if (!root) return 0;
    std::cout << "wrote the Known-Abl policy run " << o.work_dir
              << "; evaluate it with vte-trainer imitation-eval --run "
              << o.work_dir << " --dataset " << dataset_path << " --out DIR\n";
    return 0;
  }
  auto version = ExportBcPolicy(o, *ds);
  if (!version.ok()) return Fail(kCommand, version.status(), kExitFailed);
  if (!root) return 0;
  std::cout << "exported version " << *version << " under " << o.models_root
            << "\n";
  return 0;
}

}  // namespace vte::trainer
