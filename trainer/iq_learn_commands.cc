// vte-trainer iq-learn: train the conditional IQ-Learn policy on a dataset's
// demonstrations, conditioned on a bundle's embeddings (VTE, VTE-MLP) or on
// the one-hot true level (Known-Abl).
// vte-trainer iq-learn-export: a new bundle version = bundle + that policy.
// vte-trainer imitation-eval: the imitation error of a bundle's policy (or of
// a run's) on the held-out demonstrations.
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/bundle/bundle_policy.h"
#include "vte/bundle/export/iq_policy_export.h"
#include "vte/bundle/policy_conditioning.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/dist/process_group.h"
#include "vte/env/tasks.h"
#include "vte/eval/bundle_evaluation.h"
#include "vte/eval/imitation_subject.h"
#include "vte/eval/iq_actor_selection.h"
#include "vte/nn/compute_threads.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/serving/servable.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/version_folders.h"

namespace vte::trainer {
namespace {

constexpr uint64_t kImitationSeedBase = 3'000'000'000ULL;

}  // namespace

int IqLearn(const Args& args) {
  std::string config_path, bundle_dir, dataset_path, out_dir, warm_start,
      conditioning = "embedding";
  bool resume = false, quiet = false;
  int64_t stop_after = -1, total_steps = 0;
  FlagSet flags;
  flags.String("config", &config_path,
               "IqLearnConfig text proto (configs/iq_learn_<env>.pbtxt)");
  flags.String("bundle", &bundle_dir,
               "the model bundle (models/<env>/<version>): its encoder gives "
               "the embeddings, its statistics standardise observations");
  flags.String("dataset", &dataset_path,
               "trajectory dataset with held-out demonstrations (split 1)");
  flags.String("out", &out_dir,
               "output folder (checkpoints, eval.csv, curves, policy.pt)");
  flags.String("conditioning", &conditioning,
               "\"embedding\" (the bundle's z-scored posterior means) or "
               "\"one_hot_level\" (Known-Abl)");
  flags.Bool("resume", &resume,
             "continue from the newest complete checkpoint in --out");
  flags.String("warm_start", &warm_start,
               "milestone folder of an IQ-Learn run (its milestone/, or the "
               "committed copy `vte-trainer milestone restore --kind iq` "
               "prints) to continue from when --out has no checkpoint; the "
               "replay buffer starts empty");
  flags.Int("stop_after", &stop_after,
            "stop after this many steps in this process (-1: run to the end)");
  flags.Int("total_steps", &total_steps,
            "override the config's total_steps (0: keep)");
  flags.Bool("quiet", &quiet, "no progress line");
  DistributedFlagSet dist;
  dist.AddTo(flags);
  flags.Require("config", "bundle", "dataset", "out");
  const std::string cmd = "iq-learn";
  if (int rc = ParseCommandFlags(
          "vte-trainer iq-learn",
          "--config FILE --bundle DIR --dataset FILE --out DIR [--resume] "
          "[--warm_start DIR] [--conditioning embedding|one_hot_level]",
          args, flags);
      rc >= 0) {
    return rc;
  }
  auto kind = ParseActConditioning(conditioning);
  if (!kind.ok()) return Fail(cmd, kind.status());
  auto config = ReadIqLearnConfig(config_path);
  if (!config.ok()) return Fail(cmd, config.status(), kExitBadInput);
  if (total_steps > 0)
    config->mutable_off_policy()->set_total_steps(total_steps);
  SetComputeThreads(config->off_policy().torch_threads() > 0
                        ? config->off_policy().torch_threads()
                        : 1);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail(cmd, data.status(), kExitBadInput);
  auto env_id = CanonicalEnvId(config->off_policy().env());
  if (!env_id.ok()) return Fail(cmd, env_id.status(), kExitBadInput);
  auto bundle = LoadBundle(bundle_dir);
  if (!bundle.ok()) return Fail(cmd, bundle.status(), kExitBadInput);
  if (auto s =
          CheckSameTask(*env_id, *data, dataset_path, **bundle, bundle_dir);
      !s.ok()) {
    return Fail(cmd, s);
  }
  IqLearnInputs in;
  in.dataset = &*data;
  in.info = RunInfoFromBundle(**bundle, bundle_dir);
  in.info.set_dataset_path(dataset_path);
  in.info.set_command_line(
      absl::StrCat("vte-trainer iq-learn ", absl::StrJoin(args, " ")));
  // on resume the run's own conditioning.csv is used
  if (!(resume && FileExists(out_dir + "/conditioning.csv"))) {
    auto table = ConditioningFor(*kind, **bundle, *data);
    if (!table.ok()) return Fail(cmd, table.status(), kExitBadInput);
    in.conditioning = std::move(*table);
  }
  auto distributed = dist.Resolve();
  if (!distributed.ok()) return Fail(cmd, distributed.status());
  // the ranks must train the same config, bundle and data
  auto group = JoinRun(*distributed, &*config,
                       {dataset_path, bundle_dir + "/manifest.pbtxt"},
                       {conditioning, warm_start});
  if (!group.ok()) return Fail(cmd, group.status());
  IqLearnRunOptions options;
  options.out_dir = out_dir;
  options.resume = resume;
  options.warm_start_dir = warm_start;
  options.stop_after_steps = stop_after;
  options.progress = !quiet;
  options.group = group->get();
  if (auto s = TrainIqLearn(*config, in, options); !s.ok())
    return Fail(cmd, s, kExitFailed);
  return 0;
}

int IqLearnExport(const Args& args) {
  IqPolicyExportOptions o;
  FlagSet flags;
  flags.String("bundle", &o.bundle_dir,
               "the bundle version the run was trained with");
  flags.String("run", &o.run_dir, "the finished iq-learn output folder");
  flags.String("actor", &o.actor_path,
               "another actor of the run (actors/actor-<step>.pt) instead of "
               "policy.pt");
  flags.String("out_root", &o.models_root,
               "the new version goes to <out_root>/<name>/; empty: the root "
               "holding --bundle (models/ or artifacts/baselines/)");
  flags.String("name", &o.name, "model name (default: the bundle's)");
  flags.Require("bundle", "run");
  if (int rc = ParseCommandFlags("vte-trainer iq-learn-export",
                                 "--bundle DIR --run DIR [--out_root DIR]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  o.command_line =
      absl::StrCat("vte-trainer iq-learn-export ", absl::StrJoin(args, " "));
  if (o.models_root.empty()) o.models_root = RepositoryOfVersion(o.bundle_dir);
  SetComputeThreads(1);
  if (o.name.empty()) {
    auto m =
        ReadTextProto<vte::v1::ModelManifest>(o.bundle_dir + "/manifest.pbtxt");
    if (!m.ok()) return Fail("iq-learn-export", m.status(), kExitBadInput);
    o.name = m->name();
  }
  auto version = ExportIqPolicy(o);
  if (!version.ok())
    return Fail("iq-learn-export", version.status(), kExitFailed);
  std::cout << "wrote " << o.models_root << "/" << o.name << "/" << *version
            << " (act_policy CONDITIONAL_IQ)\n";
  return 0;
}

int IqSelect(const Args& args) {
  IqActorSelectionOptions o;
  std::string dataset_path;
  FlagSet flags;
  flags.String("run", &o.run_dir,
               "an iq-learn output folder with actors/ (save_eval_actors)");
  flags.String("dataset", &dataset_path, "the dataset the run was trained on");
  flags.Int("validation_demos", &o.validation_demos_per_level,
            "validation demonstrations per level: the last training "
            "episodes of each level");
  flags.Int("every", &o.every,
            "score only actors whose step is a multiple of this (0: all)");
  flags.Require("run", "dataset");
  if (int rc = ParseCommandFlags("vte-trainer iq-select",
                                 "--run DIR --dataset FILE "
                                 "[--validation_demos 10] [--every 0]",
                                 args, flags);
      rc >= 0) {
    return rc;
  }
  SetComputeThreads(1);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail("iq-select", data.status(), kExitBadInput);
  o.progress = true;
  auto chosen = SelectIqActor(*data, o);
  if (!chosen.ok()) return Fail("iq-select", chosen.status());
  std::cout << absl::StrFormat(
      "selected the actor of step %lld (validation imitation error %.1f %% "
      "over %d demonstrations per level); copied to %s/selected_policy.pt, "
      "scores in %s/actor_selection.csv\n",
      static_cast<long long>(chosen->step), 100 * chosen->score,
      o.validation_demos_per_level, o.run_dir, o.run_dir);
  return 0;
}

int ImitationEval(const Args& args) {
  std::string bundle_dir, run_dir, actor_path, dataset_path, out_dir, title;
  int episodes = 10;
  int64_t seed = 0;
  FlagSet flags;
  flags.String("bundle", &bundle_dir,
               "evaluate this bundle's Act (its policy, conditioned through "
               "Embed of each demonstration)");
  flags.String("run", &run_dir,
               "or: evaluate an iq-learn run's actor on the conditioning it "
               "was trained with (Known-Abl: the true level)");
  flags.String("actor", &actor_path,
               "with --run: another actor file than <run>/policy.pt");
  flags.String("dataset", &dataset_path,
               "the dataset with the held-out demonstrations (split 1)");
  flags.Int("episodes", &episodes, "deterministic episodes per demonstration");
  flags.Int("seed", &seed, "offset of the episodes' reset seeds");
  flags.String("out", &out_dir,
               "folder for imitation.csv (per episode) and imitation.md");
  flags.String("title", &title, "title of the markdown table");
  flags.RequireOneOf("bundle", "run");
  flags.Require("dataset", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer imitation-eval",
          "(--bundle DIR | --run DIR) --dataset FILE --out DIR", args, flags);
      rc >= 0) {
    return rc;
  }
  const std::string cmd = "imitation-eval";
  if (episodes <= 0) {
    return Fail(cmd, absl::InvalidArgumentError("--episodes must be positive"));
  }
  SetComputeThreads(1);
  auto data = ReadDataset(dataset_path);
  if (!data.ok()) return Fail(cmd, data.status(), kExitBadInput);
  auto subject =
      bundle_dir.empty()
          ? RunImitationSubject(run_dir, actor_path, *data, dataset_path)
          : BundleImitationSubject(bundle_dir, *data, dataset_path);
  if (!subject.ok()) return Fail(cmd, subject.status());
  const ImitationSubject& who = **subject;
  std::fprintf(stderr, "%zu demonstrations x %d episodes of %s...\n",
               who.demos.size(), episodes, who.description.c_str());
  auto result = EvaluateImitation(
      data->attrs.env_id, who.demos, episodes,
      kImitationSeedBase + static_cast<uint64_t>(seed),
      static_cast<int>(data->attrs.level_names.size()), who.policy);
  if (!result.ok()) return Fail(cmd, result.status(), kExitFailed);
  if (!who.act_error.ok()) return Fail(cmd, who.act_error, kExitFailed);
  auto md = WriteImitationReport(
      out_dir, *result, data->attrs.level_names,
      title.empty() ? absl::StrCat(data->attrs.env_id, ": ", who.description)
                    : title);
  if (!md.ok()) return Fail(cmd, md.status(), kExitFailed);
  std::cout << *md;
  return 0;
}

}  // namespace vte::trainer
