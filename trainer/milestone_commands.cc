// vte-trainer milestone save|restore|list: the training milestones committed
// to the tree (vte/train/milestone_store.h), so that a fresh machine
// continues the SAC, IQ-Learn and pipeline runs of $VTE_RUNS.
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "trainer/commands.h"
#include "trainer/common.h"
#include "vte/report/paper_numbers.h"
#include "vte/train/milestone_store.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/cli.h"

namespace vte::trainer {
namespace {

constexpr char kCommand[] = "milestone";
std::string Usage() {
  return absl::StrCat(
      "usage: vte-trainer milestone <action> [flags]  (from the repository "
      "root)\n"
      "  save    --kind sac|iq|pipeline [--runs DIR] [--run NAME,...]\n"
      "          copy each run's milestone into the tree (atomically)\n"
      "  restore --kind sac|iq|pipeline --name NAME [--runs DIR]\n"
      "          sac, iq: print the stored folder to pass as --warm_start;\n"
      "          pipeline: copy it to <runs>/pipeline_<env> if that is "
      "missing\n"
      "  list    [--kind sac|iq|pipeline]\n"
      "          print the stored milestones: kind, name, step, size\n"
      "names (run folder in --runs, default $VTE_RUNS or ~/vte-runs):\n"
      "  sac       <run> (hopper, walker2d_seed2)   sac_<run>\n"
      "  iq        <env>.vte, <env>.vte-mlp,        iq_<env>, iq_mlp_<env>,\n"
      "            <env>.known-abl                  iq_known_<env>\n"
      "  pipeline  <env>                            pipeline_<env>\n"
      "stores (--store): ",
      kSacMilestonesDir, ", ", kIqMilestonesDir, ",\n  ",
      kPipelineMilestonesDir, "\n",
      "vte-trainer milestone <action> --help lists the action's flags.\n");
}

std::string StoreHelp() {
  return absl::StrCat(
      "the milestones' folder; empty: the kind's folder in the tree (",
      kSacMilestonesDir, ", ", kIqMilestonesDir, ", ", kPipelineMilestonesDir,
      ")");
}

// The flags every action shares.
struct StoreFlags {
  std::string kind, runs = DefaultRunsDir(), store;
  void Add(FlagSet& flags, bool with_runs) {
    flags.String("kind", &kind, "sac, iq or pipeline");
    flags.String("store", &store, StoreHelp());
    if (with_runs) {
      flags.String("runs", &runs,
                   "the run folders ($VTE_RUNS, else ~/vte-runs)");
    }
  }
  // The parsed --kind, with `store` set to its default when empty.
  absl::StatusOr<MilestoneKind> Resolve() {
    auto k = ParseMilestoneKind(kind);
    if (!k.ok()) return Prefixed("--kind: ", k.status());
    if (store.empty()) store = DefaultMilestoneStore(*k);
    return k;
  }
};

std::string Size(int64_t bytes) {
  return absl::StrFormat("%.1f MB", static_cast<double>(bytes) / 1e6);
}

std::string Describe(const MilestoneInfo& m) {
  const std::string what =
      m.kind == MilestoneKind::kPipeline
          ? absl::StrCat(m.finished_stages, " stages finished")
      : m.kind == MilestoneKind::kSac ? absl::StrCat(m.actors, " actors")
                                      : "";
  return absl::StrFormat(
      "%-9s %-22s %9s %9s  %-18s %s", MilestoneKindName(m.kind), m.name,
      m.step >= 0 ? absl::StrCat(m.step) : "-", Size(m.bytes), what, m.dir);
}

int Save(const Args& args) {
  StoreFlags s;
  std::string names, paper_numbers = kPaperNumbersPath;
  FlagSet flags;
  s.Add(flags, /*with_runs=*/true);
  flags.String("run", &names,
               "comma-separated milestone names to save; empty: every run "
               "folder of the kind");
  flags.String("paper_numbers", &paper_numbers,
               "sac: the level returns the kept actors are near "
               "(vte.v1.PaperNumbers)");
  flags.Require("kind");
  if (int rc = ParseCommandFlags(
          "vte-trainer milestone save",
          "--kind sac|iq|pipeline [--runs DIR] [--run NAME,...]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto kind = s.Resolve();
  if (!kind.ok()) return Fail(kCommand, kind.status());
  std::optional<vte::v1::PaperNumbers> paper;
  if (*kind == MilestoneKind::kSac) {
    auto read = ReadPaperNumbers(paper_numbers);
    if (!read.ok()) return Fail(kCommand, read.status(), kExitBadInput);
    paper = std::move(*read);
  }
  MilestoneSaveOptions o;
  o.kind = *kind;
  o.runs_dir = s.runs;
  o.store_dir = s.store;
  std::vector<std::string> selected =
      absl::StrSplit(names, ',', absl::SkipEmpty());
  o.names = std::move(selected);
  o.paper_numbers = paper ? &*paper : nullptr;
  auto result = SaveMilestones(o);
  if (!result.ok()) return Fail(kCommand, result.status());
  for (const std::string& line : result->skipped)
    std::cerr << "vte-trainer milestone: " << line << "; skipped\n";
  for (const MilestoneInfo& m : result->saved) std::cout << Describe(m) << "\n";
  if (result->saved.empty()) {
    std::cerr << "vte-trainer milestone: no " << s.kind << " milestone saved"
              << " from " << s.runs << "\n";
  }
  return 0;
}

int Restore(const Args& args) {
  StoreFlags s;
  std::string name;
  FlagSet flags;
  s.Add(flags, /*with_runs=*/true);
  flags.String("name", &name, "the milestone (see vte-trainer milestone)");
  flags.Require("kind", "name");
  if (int rc = ParseCommandFlags(
          "vte-trainer milestone restore",
          "--kind sac|iq|pipeline --name NAME [--runs DIR]\n"
          "stdout: the folder to pass as --warm_start (sac, iq), else nothing",
          args, flags);
      rc >= 0) {
    return rc;
  }
  auto kind = s.Resolve();
  if (!kind.ok()) return Fail(kCommand, kind.status());
  auto r = RestoreMilestone(*kind, name, s.store, s.runs);
  if (!r.ok()) return Fail(kCommand, r.status());
  std::cerr << "vte-trainer milestone: " << r->message << "\n";
  if (!r->warm_start.empty()) std::cout << r->warm_start << "\n";
  return 0;
}

int List(const Args& args) {
  StoreFlags s;
  FlagSet flags;
  s.Add(flags, /*with_runs=*/false);
  if (int rc = ParseCommandFlags("vte-trainer milestone list",
                                 "[--kind sac|iq|pipeline] [--store DIR]", args,
                                 flags);
      rc >= 0) {
    return rc;
  }
  if (s.kind.empty() && !s.store.empty()) {
    return Fail(kCommand, absl::InvalidArgumentError("--store needs --kind"));
  }
  const std::vector<std::string> kinds =
      s.kind.empty() ? std::vector<std::string>{"sac", "iq", "pipeline"}
                     : std::vector<std::string>{s.kind};
  std::cout << absl::StrFormat("%-9s %-22s %9s %9s  %-18s %s\n", "kind", "name",
                               "step", "size", "", "folder");
  for (const std::string& k : kinds) {
    StoreFlags each = s;
    each.kind = k;
    auto kind = each.Resolve();
    if (!kind.ok()) return Fail(kCommand, kind.status());
    auto listed = ListMilestones(*kind, each.store);
    if (!listed.ok()) return Fail(kCommand, listed.status());
    for (const MilestoneInfo& m : *listed) std::cout << Describe(m) << "\n";
  }
  return 0;
}

}  // namespace

int Milestone(const Args& args) {
  const std::string action = args.empty() ? "" : args[0];
  const Args rest(args.empty() ? args.end() : args.begin() + 1, args.end());
  if (action == "save") return Save(rest);
  if (action == "restore") return Restore(rest);
  if (action == "list") return List(rest);
  if (action == "--help" || action == "-h" || action == "help") {
    std::cout << Usage();
    return 0;
  }
  std::cerr << Usage();
  if (action.empty()) return kExitBadInput;
  return Fail(kCommand,
              absl::InvalidArgumentError(absl::StrCat(
                  "unknown action \"", action, "\" (save, restore or list)")),
              kExitBadInput);
}

}  // namespace vte::trainer
