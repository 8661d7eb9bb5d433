// vte-trainer pick-levels and collect: from SAC runs to the three-level
// datasets.
#include <filesystem>
#include <iostream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/datagen/collection.h"
#include "vte/datagen/level_targets.h"
#include "vte/env/tasks.h"
#include "vte/nn/compute_threads.h"
#include "vte/report/paper_numbers.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/sac_config.pb.h"

namespace vte::trainer {
namespace {

// "low=a,medium=b" -> {(low, a), (medium, b)}
absl::StatusOr<std::vector<std::pair<std::string, std::string>>> ParsePairs(
    const std::string& flag, const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  for (absl::string_view part : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    std::vector<std::string> kv = absl::StrSplit(part, absl::MaxSplits('=', 1));
    if (kv.size() != 2 || kv[0].empty() || kv[1].empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--", flag, ": '", part, "' is not name=value"));
    }
    out.emplace_back(kv[0], kv[1]);
  }
  if (out.empty())
    return absl::InvalidArgumentError(absl::StrCat("--", flag, " is empty"));
  return out;
}

constexpr char kPickLevels[] = "pick-levels";
constexpr char kCollect[] = "collect";

std::string Joined(const Args& args, const char* cmd) {
  std::string s = absl::StrCat("vte-trainer ", cmd);
  for (const auto& a : args) absl::StrAppend(&s, " ", a);
  return s;
}

}  // namespace

namespace {

// "low=409,medium=885,expert=3207" -> level targets.
absl::StatusOr<std::vector<std::pair<std::string, double>>> ParseTargets(
    const std::string& flag) {
  VTE_ASSIGN_OR_RETURN(auto pairs, ParsePairs("targets", flag));
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [name, value] : pairs) {
    double v;
    if (!absl::SimpleAtod(value, &v)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--targets: '", value, "' is not a number"));
    }
    out.emplace_back(name, v);
  }
  return out;
}

// The task of a SAC run folder and the paper's level returns for it (empty
// for a task the paper gives none for).
struct RunPaperLevels {
  std::string env_id;
  std::vector<vte::v1::PaperMeanStd> levels;
};
absl::StatusOr<RunPaperLevels> PaperLevelsOfRun(const std::string& run,
                                                const std::string& paper_path) {
  VTE_ASSIGN_OR_RETURN(
      auto config, ReadTextProto<vte::v1::SacConfig>(run + "/config.pbtxt"));
  RunPaperLevels out;
  VTE_ASSIGN_OR_RETURN(out.env_id, CanonicalEnvId(config.off_policy().env()));
  VTE_ASSIGN_OR_RETURN(auto paper, ReadPaperNumbers(paper_path));
  if (const auto* figures = PaperFiguresFor(paper, out.env_id)) {
    out.levels.assign(figures->level_returns().begin(),
                      figures->level_returns().end());
  }
  return out;
}

// Without --targets: the paper's dataset returns of the run's task
// (paper_path), or, for a task the paper gives none for, 1/4 and 1/2 of the
// way from a random policy to the run's steadiest best evaluation.
absl::StatusOr<std::vector<std::pair<std::string, double>>> DefaultTargets(
    const std::string& run, const std::string& paper_path, uint64_t seed) {
  VTE_ASSIGN_OR_RETURN(const RunPaperLevels paper,
                       PaperLevelsOfRun(run, paper_path));
  std::vector<std::pair<std::string, double>> out;
  if (paper.levels.size() == 3) {
    const char* kLevels[] = {"low", "medium", "expert"};
    for (int i = 0; i < 3; ++i)
      out.emplace_back(kLevels[i], paper.levels[i].mean());
    absl::PrintF("targets: the paper's dataset returns of %s (%s)\n",
                 paper.env_id, paper_path);
    return out;
  }
  VTE_ASSIGN_OR_RETURN(auto derived,
                       DeriveRandomToExpertTargets(run, 100, seed));
  absl::PrintF(
      "targets of %s (no paper returns): random policy %.1f +- %.1f (100 "
      "episodes), expert = step %d at %.1f +- %.1f; low / medium at 1/4 and "
      "1/2 of the way\n",
      paper.env_id, derived.random_return, derived.random_std,
      derived.expert_step, derived.expert_return, derived.expert_std);
  return derived.targets;
}

// --band_sd: per level, k x the paper's std of its dataset returns (the
// run's task must have them).
absl::StatusOr<std::vector<double>> PaperBandHalfWidths(
    const std::string& run, const std::string& paper_path, double k,
    size_t levels) {
  VTE_ASSIGN_OR_RETURN(const RunPaperLevels paper,
                       PaperLevelsOfRun(run, paper_path));
  if (paper.levels.size() != levels) {
    return absl::InvalidArgumentError(
        absl::StrCat("--band_sd: ", paper_path, " has no ", levels,
                     " level returns of ", paper.env_id));
  }
  std::vector<double> out;
  for (const auto& level : paper.levels) out.push_back(k * level.std());
  return out;
}

}  // namespace

int PickLevels(const Args& args) {
  std::string run, targets, out, paper_path = kPaperNumbersPath;
  int64_t seed = 0;
  int episodes = 20, candidates = 3;
  double max_band = 0.15, std_weight = 0.0, det_weight = 0.0, band_sd = 0.0;
  FlagSet flags;
  flags.String("run", &run,
               "SAC run folder (eval.csv, actors/); several, comma-separated, "
               "for one run and a re-run of its first steps evaluated more "
               "often");
  flags.String("targets", &targets,
               "level=target_return list, in level order; empty: the "
               "paper's dataset returns of the task, or for a task without "
               "them 1/4 and 1/2 of the way from a random policy to the "
               "run's steadiest best evaluation");
  flags.String("paper_numbers", &paper_path,
               "the paper's figures (the default targets)");
  flags.String("out", &out,
               "folder to write <level>/{actor.pt,manifest.pbtxt} into");
  flags.Int("seed", &seed, "seed of the measuring episodes");
  flags.Int("episodes", &episodes,
            "sampled-action episodes measured per candidate");
  flags.Double("max_band", &max_band,
               "band half-width at most this fraction of the return");
  flags.Double("band_sd", &band_sd,
               "> 0: each band is its target +- this x the paper's std of the "
               "level (2 x sqrt 3 = 3.46 keeps a level's std within 2x the "
               "paper's); 0: around the measured return (--max_band)");
  flags.Double("std_weight", &std_weight,
               "score = |sampled mean - target| + this x sampled std (1 "
               "prefers consistent policies)");
  flags.Double("det_weight", &det_weight,
               "adds this x (|deterministic mean - sampled mean| + "
               "deterministic std): 1 prefers actors that behave alike "
               "under their mean action, as the imitation protocol runs them");
  flags.Int("candidates", &candidates,
            "best logged evaluations re-measured per level");
  flags.Require("run", "out");
  if (int rc = ParseCommandFlags(
          "vte-trainer pick-levels",
          "--run DIR [--targets low=R,medium=R,expert=R] --out DIR", args,
          flags);
      rc >= 0) {
    return rc;
  }
  PickOptions o;
  o.run_dirs = absl::StrSplit(run, ',', absl::SkipEmpty());
  if (o.run_dirs.empty()) {
    return Fail(kPickLevels, absl::InvalidArgumentError("--run: empty"),
                kExitBadInput);
  }
  o.seed = static_cast<uint64_t>(seed);
  o.sample_episodes = episodes;
  o.max_band_fraction = max_band;
  o.std_weight = std_weight;
  o.det_weight = det_weight;
  o.candidates = candidates;
  SetComputeThreads(1);
  auto parsed = targets.empty()
                    ? DefaultTargets(o.run_dirs.front(), paper_path, o.seed)
                    : ParseTargets(targets);
  if (!parsed.ok()) return Fail(kPickLevels, parsed.status(), kExitBadInput);
  o.targets = *std::move(parsed);
  if (band_sd > 0) {
    auto widths = PaperBandHalfWidths(o.run_dirs.front(), paper_path, band_sd,
                                      o.targets.size());
    if (!widths.ok()) return Fail(kPickLevels, widths.status());
    o.band_half_widths = *std::move(widths);
  }
  auto picked = vte::PickLevels(o, out);
  if (!picked.ok()) return Fail(kPickLevels, picked.status(), kExitFailed);
  std::cout << FormatPickedLevels(*picked);
  return 0;
}

namespace {

// Creates the output's folder if needed and proves a file can be created
// there (the dataset writer's temporary name, removed again).
absl::Status CheckWritableOutput(const std::string& out) {
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  if (!parent.empty()) VTE_RETURN_IF_ERROR(MakeDirectories(parent.string()));
  const std::string probe = TemporaryPathFor(out);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(probe, ""));
  std::error_code ec;
  std::filesystem::remove(probe, ec);
  return absl::OkStatus();
}

}  // namespace

int Collect(const Args& args) {
  std::string env, levels_flag, policies, out;
  int episodes = 300, demos = 10, num_envs = 10;
  int64_t seed = 0;
  FlagSet flags;
  flags.String("env", &env,
               "environment id or alias (checked against the policies)");
  flags.String(
      "levels", &levels_flag,
      "level=policy_dir list (each dir holds actor.pt + manifest.pbtxt)");
  flags.String("policies", &policies,
               "shortcut: a folder with low/, medium/, expert/ policy dirs");
  flags.Int("episodes", &episodes, "training episodes per level (split 0)");
  flags.Int("demos", &demos, "held-out demonstrations per level (split 1)");
  flags.Int("num_envs", &num_envs,
            "environments stepped together (part of the determinism key)");
  flags.Int("seed", &seed, "collection seed");
  flags.String("out", &out, "output HDF5 file");
  flags.Require("out");
  flags.RequireOneOf("levels", "policies");
  if (int rc = ParseCommandFlags(
          "vte-trainer collect",
          "--env hopper --levels low=DIR,medium=DIR,expert=DIR --seed S --out "
          "data/hopper.h5",
          args, flags);
      rc >= 0) {
    return rc;
  }
  std::vector<std::pair<std::string, std::string>> pairs;
  if (!policies.empty()) {
    for (const char* l : {"low", "medium", "expert"})
      pairs.emplace_back(l, policies + "/" + l);
  } else {
    auto parsed = ParsePairs("levels", levels_flag);
    if (!parsed.ok()) return Fail(kCollect, parsed.status(), kExitBadInput);
    pairs = *parsed;
  }
  auto levels = ReadLevelPolicies(pairs, env);
  if (!levels.ok()) return Fail(kCollect, levels.status(), kExitBadInput);
  // Collection takes minutes to hours: make sure its result can be written
  // before starting, not after.
  if (auto s = CheckWritableOutput(out); !s.ok())
    return Fail(kCollect, Prefixed("--out ", s), kExitBadInput);
  CollectOptions o;
  o.train_episodes = episodes;
  o.demo_episodes = demos;
  o.seed = static_cast<uint64_t>(seed);
  o.num_envs = num_envs;
  o.creator = Joined(args, "collect");
  SetComputeThreads(1);
  auto ds = CollectLevels(*levels, o);
  if (!ds.ok()) return Fail(kCollect, ds.status(), kExitFailed);
  if (auto s = WriteDataset(out, *ds); !s.ok())
    return Fail(kCollect, s, kExitFailed);
  std::cout << SummarizeDataset(*ds);
  return 0;
}

}  // namespace vte::trainer
