#include "vte/train/milestone_store.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>
#include <utility>

#include "absl/functional/function_ref.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"
#include "vte/train/checkpoint_folder.h"
#include "vte/util/artifact_paths.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/v1/checkpoint.pb.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {
namespace {

namespace fs = std::filesystem;
using vte::v1::ProvenanceInfo;
using vte::v1::TrainingCheckpoint;

constexpr char kSacPrefix[] = "sac_";
constexpr char kPipelinePrefix[] = "pipeline_";

struct IqMethod {
  const char* prefix;
  const char* method;
};
// Longest prefix first: iq_known_* and iq_mlp_* folders are iq_* too.
constexpr IqMethod kIqMethods[] = {
    {"iq_known_", "known-abl"}, {"iq_mlp_", "vte-mlp"}, {"iq_", "vte"}};

// The level tolerance: a quarter of the target's magnitude.
constexpr double kLevelTolerance = 0.25;

absl::Status CheckFolderName(absl::string_view name, absl::string_view what) {
  if (name.empty() || name == "." || name == ".." ||
      absl::StrContains(name, '/') || absl::EndsWith(name, ".tmp") ||
      absl::EndsWith(name, ".old")) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " \"", name, "\" is not a milestone name"));
  }
  return absl::OkStatus();
}

absl::Status ListingError(const fs::path& dir, const std::error_code& ec) {
  return absl::NotFoundError(
      absl::StrCat("cannot list ", dir.string(), ": ", ec.message()));
}

// The sub-folders (or, with `folders` false, the regular files) of `dir`
// by name, without hidden ones.
absl::StatusOr<std::vector<fs::path>> Entries(const fs::path& dir,
                                              bool folders) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    if (folders ? it->is_directory(ec) : it->is_regular_file(ec))
      out.push_back(it->path());
  }
  if (ec) return ListingError(dir, ec);
  std::sort(out.begin(), out.end());
  return out;
}

absl::Status CopyFile(const fs::path& from, const fs::path& to) {
  VTE_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(from.string()));
  return WriteFileAtomically(to.string(), bytes);
}

// Copies the tree `from` into `to` (created if missing).
absl::Status CopyTree(const fs::path& from, const fs::path& to) {
  VTE_RETURN_IF_ERROR(MakeDirectories(to.string()));
  std::error_code ec;
  for (fs::directory_iterator it(from, ec), end; !ec && it != end;
       it.increment(ec)) {
    const fs::path target = to / it->path().filename();
    if (it->is_directory(ec)) {
      VTE_RETURN_IF_ERROR(CopyTree(it->path(), target));
    } else {
      VTE_RETURN_IF_ERROR(CopyFile(it->path(), target));
    }
  }
  if (ec) return ListingError(from, ec);
  return absl::OkStatus();
}

int64_t TreeBytes(const fs::path& dir) {
  int64_t bytes = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (it->is_regular_file(ec))
      bytes += static_cast<int64_t>(it->file_size(ec));
  }
  return bytes;
}

std::string OldPath(const std::string& dst) { return dst + ".old"; }

// Undoes a replacement killed between its two renames: dst.old back as dst.
absl::Status RecoverInterruptedReplace(const std::string& dst) {
  std::error_code ec;
  if (!fs::exists(dst, ec) && fs::is_directory(OldPath(dst), ec))
    return CommitTemporaryFile(OldPath(dst), dst);
  return absl::OkStatus();
}

// Puts the complete folder `tmp` in the place of `dst` (see the header).
absl::Status ReplaceFolder(const std::string& tmp, const std::string& dst) {
  std::error_code ec;
  fs::remove_all(OldPath(dst), ec);
  const bool had = fs::exists(dst, ec);
  if (had) VTE_RETURN_IF_ERROR(CommitTemporaryFile(dst, OldPath(dst)));
  if (absl::Status s = CommitTemporaryFile(tmp, dst); !s.ok()) {
    if (had) fs::rename(OldPath(dst), dst, ec);
    return s;
  }
  fs::remove_all(OldPath(dst), ec);
  return absl::OkStatus();
}

// Builds a milestone in dst.tmp with `build`, then replaces dst by it. On
// error dst.tmp is removed and dst is left as it was.
absl::Status WriteMilestoneFolder(
    const std::string& dst,
    absl::FunctionRef<absl::Status(const fs::path& tmp)> build) {
  VTE_RETURN_IF_ERROR(RecoverInterruptedReplace(dst));
  const std::string tmp = dst + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  absl::Status s = MakeDirectories(tmp);
  if (s.ok()) s = build(tmp);
  if (s.ok()) s = ReplaceFolder(tmp, dst);
  if (!s.ok()) fs::remove_all(tmp, ec);
  return s;
}

absl::StatusOr<MilestoneInfo> Describe(MilestoneKind kind,
                                       const std::string& name,
                                       const fs::path& dir) {
  MilestoneInfo info;
  info.kind = kind;
  info.name = name;
  info.dir = dir.string();
  info.bytes = TreeBytes(dir);
  std::error_code ec;
  if (kind == MilestoneKind::kPipeline) {
    const fs::path state = dir / "pipeline.pbtxt";
    if (fs::exists(state, ec)) {
      VTE_ASSIGN_OR_RETURN(const ProvenanceInfo p,
                           ReadTextProto<ProvenanceInfo>(state.string()));
      info.finished_stages = static_cast<int>(p.stage_seconds().size());
    }
    return info;
  }
  const fs::path state = dir / "state.pbtxt";
  if (fs::exists(state, ec)) {
    VTE_ASSIGN_OR_RETURN(const TrainingCheckpoint c,
                         ReadTextProto<TrainingCheckpoint>(state.string()));
    info.step = c.step();
  }
  if (fs::is_directory(dir / "actors", ec)) {
    VTE_ASSIGN_OR_RETURN(const auto actors, Entries(dir / "actors", false));
    info.actors = static_cast<int>(actors.size());
  }
  return info;
}

// The rows' (step, sample_return_mean) of a SAC run's eval.csv.
absl::StatusOr<std::vector<std::pair<int64_t, double>>> SacEvaluations(
    const fs::path& eval_csv) {
  VTE_ASSIGN_OR_RETURN(const CsvWriter::Table t,
                       CsvWriter::Read(eval_csv.string()));
  const int step = t.Column("step"), ret = t.Column("sample_return_mean");
  if (step < 0 || ret < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        eval_csv.string(), " has no step or sample_return_mean column"));
  }
  std::vector<std::pair<int64_t, double>> rows;
  for (const auto& row : t.rows)
    rows.emplace_back(std::llround(row[step]), row[ret]);
  return rows;
}

absl::Status SaveSacRun(const fs::path& run, const std::string& name,
                        const std::string& dst,
                        const vte::v1::PaperNumbers* paper) {
  const fs::path milestone = run / "milestone";
  TrainingCheckpoint state;
  VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(milestone.string(), &state));
  VTE_ASSIGN_OR_RETURN(const auto evaluations,
                       SacEvaluations(run / "eval.csv"));
  auto env_id = CanonicalEnvId(name.substr(0, name.find('_')));
  if (!env_id.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot tell the environment of ", run.string(), ": ",
                     env_id.status().message()));
  }
  std::vector<double> returns;
  for (const auto& [step, ret] : evaluations) returns.push_back(ret);
  const std::vector<double> targets = SacActorTargets(paper, *env_id, returns);
  return WriteMilestoneFolder(dst, [&](const fs::path& tmp) -> absl::Status {
    for (const char* f : {"agent.pt", "state.pbtxt"})
      VTE_RETURN_IF_ERROR(CopyFile(milestone / f, tmp / f));
    for (const char* f : {"eval.csv", "config.pbtxt"})
      VTE_RETURN_IF_ERROR(CopyFile(run / f, tmp / f));
    std::error_code ec;
    if (fs::exists(run / "learning_curve.svg", ec)) {
      VTE_RETURN_IF_ERROR(
          CopyFile(run / "learning_curve.svg", tmp / "learning_curve.svg"));
    }
    const fs::path stored_actors = fs::path(dst) / "actors";
    if (fs::is_directory(stored_actors, ec))
      VTE_RETURN_IF_ERROR(CopyTree(stored_actors, tmp / "actors"));
    for (const auto& [step, ret] : evaluations) {
      const std::string actor = StepName("actor", step, ".pt");
      if (!NearLevelTarget(ret, targets) ||
          !fs::exists(run / "actors" / actor, ec)) {
        continue;
      }
      VTE_RETURN_IF_ERROR(MakeDirectories((tmp / "actors").string()));
      VTE_RETURN_IF_ERROR(
          CopyFile(run / "actors" / actor, tmp / "actors" / actor));
    }
    return absl::OkStatus();
  });
}

absl::Status SaveIqRun(const fs::path& run, const std::string& dst) {
  const fs::path milestone = run / "milestone";
  TrainingCheckpoint state;
  VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(milestone.string(), &state));
  return WriteMilestoneFolder(
      dst, [&](const fs::path& tmp) { return CopyTree(milestone, tmp); });
}

// A stage folder's files (no leftovers of atomic writes) and, unless the
// stage finished, its newest checkpoint.
absl::Status SavePipelineStage(const fs::path& stage, const fs::path& to,
                               bool finished) {
  VTE_RETURN_IF_ERROR(MakeDirectories(to.string()));
  VTE_ASSIGN_OR_RETURN(const auto files, Entries(stage, false));
  for (const fs::path& f : files) {
    if (absl::StrContains(f.filename().string(), ".tmp")) continue;
    VTE_RETURN_IF_ERROR(CopyFile(f, to / f.filename()));
  }
  if (finished) return absl::OkStatus();
  const std::vector<std::string> ckpts =
      CheckpointDirsNewestFirst(stage.string());
  if (ckpts.empty()) return absl::OkStatus();
  const fs::path newest(ckpts.front());
  return CopyTree(newest, to / "checkpoints" / newest.filename());
}

absl::Status SavePipelineRun(const fs::path& run, const std::string& dst) {
  const fs::path state_path = run / "pipeline.pbtxt";
  std::error_code ec;
  const bool has_state = fs::exists(state_path, ec);
  ProvenanceInfo state;  // without pipeline.pbtxt no stage has finished
  if (has_state) {
    VTE_ASSIGN_OR_RETURN(state,
                         ReadTextProto<ProvenanceInfo>(state_path.string()));
  }
  VTE_ASSIGN_OR_RETURN(const auto stages, Entries(run, true));
  return WriteMilestoneFolder(dst, [&](const fs::path& tmp) -> absl::Status {
    if (has_state)
      VTE_RETURN_IF_ERROR(CopyFile(state_path, tmp / "pipeline.pbtxt"));
    for (const fs::path& stage : stages) {
      const std::string name = stage.filename().string();
      if (absl::StrContains(name, ".tmp")) continue;
      VTE_RETURN_IF_ERROR(SavePipelineStage(
          stage, tmp / name, state.stage_seconds().contains(name)));
    }
    return absl::OkStatus();
  });
}

// (run folder, milestone name) of every run the options select; requested
// names without a run folder go to `skipped`.
absl::StatusOr<std::vector<std::pair<fs::path, std::string>>> SelectedRuns(
    const MilestoneSaveOptions& o, std::vector<std::string>* skipped) {
  std::vector<std::pair<fs::path, std::string>> runs;
  if (o.names.empty()) {
    VTE_ASSIGN_OR_RETURN(const auto folders, Entries(o.runs_dir, true));
    for (const fs::path& f : folders) {
      auto name = MilestoneNameFor(o.kind, f.filename().string());
      if (name.ok()) runs.emplace_back(f, *name);
    }
    return runs;
  }
  for (const std::string& name : o.names) {
    VTE_ASSIGN_OR_RETURN(const std::string folder, RunFolderFor(o.kind, name));
    const fs::path run = fs::path(o.runs_dir) / folder;
    std::error_code ec;
    if (fs::is_directory(run, ec)) {
      runs.emplace_back(run, name);
    } else {
      skipped->push_back(
          absl::StrCat("no run folder ", run.string(), " for ", name));
    }
  }
  return runs;
}

}  // namespace

absl::StatusOr<MilestoneKind> ParseMilestoneKind(absl::string_view text) {
  if (text == "sac") return MilestoneKind::kSac;
  if (text == "iq") return MilestoneKind::kIq;
  if (text == "pipeline") return MilestoneKind::kPipeline;
  return absl::InvalidArgumentError(absl::StrCat(
      "milestone kind must be sac, iq or pipeline, got \"", text, "\""));
}

const char* MilestoneKindName(MilestoneKind kind) {
  switch (kind) {
    case MilestoneKind::kSac:
      return "sac";
    case MilestoneKind::kIq:
      return "iq";
    case MilestoneKind::kPipeline:
      return "pipeline";
  }
  return "?";
}

const char* DefaultMilestoneStore(MilestoneKind kind) {
  switch (kind) {
    case MilestoneKind::kSac:
      return kSacMilestonesDir;
    case MilestoneKind::kIq:
      return kIqMilestonesDir;
    case MilestoneKind::kPipeline:
      return kPipelineMilestonesDir;
  }
  return "";
}

absl::StatusOr<std::string> RunFolderFor(MilestoneKind kind,
                                         absl::string_view name) {
  VTE_RETURN_IF_ERROR(CheckFolderName(name, MilestoneKindName(kind)));
  switch (kind) {
    case MilestoneKind::kSac:
      return absl::StrCat(kSacPrefix, name);
    case MilestoneKind::kPipeline:
      return absl::StrCat(kPipelinePrefix, name);
    case MilestoneKind::kIq:
      break;
  }
  const size_t dot = name.rfind('.');
  if (dot != absl::string_view::npos && dot > 0) {
    const absl::string_view env = name.substr(0, dot);
    const absl::string_view method = name.substr(dot + 1);
    for (const IqMethod& m : kIqMethods) {
      if (method == m.method) return absl::StrCat(m.prefix, env);
    }
  }
  return absl::InvalidArgumentError(
      absl::StrCat("iq milestone \"", name,
                   "\" is not <env>.vte, <env>.vte-mlp or <env>.known-abl"));
}

absl::StatusOr<std::string> MilestoneNameFor(MilestoneKind kind,
                                             absl::string_view run_folder) {
  auto rest = [&](absl::string_view prefix) -> absl::string_view {
    return absl::StartsWith(run_folder, prefix) &&
                   run_folder.size() > prefix.size()
               ? run_folder.substr(prefix.size())
               : absl::string_view();
  };
  std::string out;
  switch (kind) {
    case MilestoneKind::kSac:
      out = std::string(rest(kSacPrefix));
      break;
    case MilestoneKind::kPipeline:
      out = std::string(rest(kPipelinePrefix));
      break;
    case MilestoneKind::kIq:
      for (const IqMethod& m : kIqMethods) {
        if (const absl::string_view env = rest(m.prefix); !env.empty()) {
          out = absl::StrCat(env, ".", m.method);
          break;
        }
      }
      break;
  }
  if (out.empty() || !CheckFolderName(out, "").ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        run_folder, " is not a ", MilestoneKindName(kind), "_* run folder"));
  }
  return out;
}

std::vector<double> SacActorTargets(const vte::v1::PaperNumbers* paper,
                                    absl::string_view env_id,
                                    const std::vector<double>& returns) {
  std::vector<double> targets;
  if (paper != nullptr) {
    for (const auto& env : paper->envs()) {
      if (env.env_id() != env_id) continue;
      for (const auto& level : env.level_returns())
        targets.push_back(level.mean());
    }
  }
  if (!targets.empty()) return targets;
  std::vector<double> finite;
  for (double r : returns) {
    if (std::isfinite(r)) finite.push_back(r);
  }
  if (finite.empty()) return targets;
  const auto [lo, hi] = std::minmax_element(finite.begin(), finite.end());
  for (double fraction : {0.25, 0.5, 1.0})
    targets.push_back(*lo + fraction * (*hi - *lo));
  return targets;
}

bool NearLevelTarget(double value, const std::vector<double>& targets) {
  for (double t : targets) {
    if (std::abs(value - t) <= kLevelTolerance * std::abs(t)) return true;
  }
  return false;
}

absl::StatusOr<MilestoneSaveResult> SaveMilestones(
    const MilestoneSaveOptions& o) {
  MilestoneSaveResult result;
  VTE_ASSIGN_OR_RETURN(const auto runs, SelectedRuns(o, &result.skipped));
  if (!runs.empty()) VTE_RETURN_IF_ERROR(MakeDirectories(o.store_dir));
  for (const auto& [run, name] : runs) {
    std::error_code ec;
    if (o.kind != MilestoneKind::kPipeline &&
        !fs::exists(run / "milestone" / "state.pbtxt", ec)) {
      result.skipped.push_back(absl::StrCat(
          run.string(), " has no milestone yet (",
          o.kind == MilestoneKind::kSac
              ? "one is written at every checkpoint"
              : "resume it once with the current vte-trainer to write one",
          ")"));
      continue;
    }
    const std::string dst = (fs::path(o.store_dir) / name).string();
    absl::Status s;
    switch (o.kind) {
      case MilestoneKind::kSac:
        s = SaveSacRun(run, name, dst, o.paper_numbers);
        break;
      case MilestoneKind::kIq:
        s = SaveIqRun(run, dst);
        break;
      case MilestoneKind::kPipeline:
        s = SavePipelineRun(run, dst);
        break;
    }
    if (!s.ok()) {
      return absl::Status(
          s.code(), absl::StrCat("saving ", run.string(), " as ", dst, ": ",
                                 s.message()));
    }
    VTE_ASSIGN_OR_RETURN(MilestoneInfo info, Describe(o.kind, name, dst));
    result.saved.push_back(std::move(info));
  }
  return result;
}

absl::StatusOr<std::vector<MilestoneInfo>> ListMilestones(
    MilestoneKind kind, const std::string& store_dir) {
  std::vector<MilestoneInfo> out;
  std::error_code ec;
  if (!fs::is_directory(store_dir, ec)) return out;
  VTE_ASSIGN_OR_RETURN(auto folders, Entries(store_dir, true));
  for (const fs::path& f : folders) {
    const std::string name = f.filename().string();
    if (!absl::EndsWith(name, ".old")) continue;
    const std::string base = f.string().substr(0, f.string().size() - 4);
    VTE_RETURN_IF_ERROR(RecoverInterruptedReplace(base));
  }
  VTE_ASSIGN_OR_RETURN(folders, Entries(store_dir, true));
  for (const fs::path& f : folders) {
    const std::string name = f.filename().string();
    if (!CheckFolderName(name, "").ok()) continue;
    VTE_ASSIGN_OR_RETURN(MilestoneInfo info, Describe(kind, name, f));
    out.push_back(std::move(info));
  }
  return out;
}

absl::StatusOr<MilestoneRestore> RestoreMilestone(MilestoneKind kind,
                                                  const std::string& name,
                                                  const std::string& store_dir,
                                                  const std::string& runs_dir) {
  VTE_ASSIGN_OR_RETURN(const std::string run_folder, RunFolderFor(kind, name));
  const std::string stored = (fs::path(store_dir) / name).string();
  VTE_RETURN_IF_ERROR(RecoverInterruptedReplace(stored));
  MilestoneRestore r;
  std::error_code ec;
  if (!fs::is_directory(stored, ec)) {
    r.message =
        absl::StrCat("no stored milestone ", stored, "; nothing to restore");
    return r;
  }
  const fs::path run = fs::path(runs_dir) / run_folder;
  if (kind != MilestoneKind::kPipeline) {
    TrainingCheckpoint state;
    VTE_RETURN_IF_ERROR(ReadVerifiedCheckpoint(stored, &state));
    r.warm_start = fs::absolute(stored, ec).lexically_normal().string();
    r.message =
        CheckpointDirsNewestFirst(run.string()).empty()
            ? absl::StrCat(run.string(), " continues from the milestone ",
                           stored, " at step ", state.step())
            : absl::StrCat(run.string(),
                           " has checkpoints of its own and resumes from "
                           "them; the milestone ",
                           stored, " (step ", state.step(),
                           ") is used only without one");
    return r;
  }
  if (fs::exists(run, ec)) {
    r.message = absl::StrCat(run.string(),
                             " exists and resumes its own stages; nothing "
                             "restored from ",
                             stored);
    return r;
  }
  const std::string tmp = run.string() + ".tmp";
  fs::remove_all(tmp, ec);
  absl::Status s = CopyTree(stored, tmp);
  if (s.ok()) s = CommitTemporaryFile(tmp, run.string());
  if (!s.ok()) {
    fs::remove_all(tmp, ec);
    return absl::Status(
        s.code(), absl::StrCat("restoring ", stored, " to ", run.string(), ": ",
                               s.message()));
  }
  r.restored_run = fs::absolute(run, ec).lexically_normal().string();
  r.message = absl::StrCat("copied ", stored, " to ", run.string());
  return r;
}

}  // namespace vte
