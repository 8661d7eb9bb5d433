#include "vte/eval/iq_actor_selection.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/rl/conditioning_table.h"
#include "vte/rl/iq_learn_training.h"
#include "vte/rl/sac.h"
#include "vte/rollout/imitation_evaluation.h"
#include "vte/rollout/validation_score.h"
#include "vte/train/obs_standardizer.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/progress.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

// (step, path) of every actors/actor-<step>.pt, by step.
absl::StatusOr<std::vector<std::pair<int64_t, std::string>>> SavedActors(
    const std::string& run_dir) {
  const std::string dir = run_dir + "/actors";
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    return absl::NotFoundError(
        absl::StrCat("cannot list ", dir, ": ", ec.message(),
                     " (the run needs save_eval_actors: true)"));
  }
  std::vector<std::pair<int64_t, std::string>> out;
  for (const fs::directory_entry& entry : it) {
    const std::string name = entry.path().filename().string();
    if (!absl::StartsWith(name, "actor-") || !absl::EndsWith(name, ".pt"))
      continue;
    int64_t step = 0;
    if (!absl::SimpleAtoi(name.substr(6, name.size() - 9), &step)) continue;
    out.emplace_back(step, entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

absl::StatusOr<IqActorSelection> SelectIqActor(
    const TrajectoryDataset& ds, const IqActorSelectionOptions& o) {
  if (o.validation_demos_per_level <= 0 || o.every < 0) {
    return absl::InvalidArgumentError(
        "validation_demos_per_level must be positive and every >= 0");
  }
  VTE_ASSIGN_OR_RETURN(const vte::v1::IqLearnRunInfo info,
                       ReadIqLearnRunInfo(o.run_dir));
  if (info.env_id() != ds.attrs.env_id) {
    return absl::InvalidArgumentError(
        absl::StrCat(o.run_dir, " is a run of ", info.env_id(),
                     ", the dataset is of ", ds.attrs.env_id));
  }
  VTE_ASSIGN_OR_RETURN(const ConditioningTable table,
                       ReadConditioningCsv(o.run_dir + "/conditioning.csv",
                                           info.conditioning()));
  VTE_RETURN_IF_ERROR(ValidateConditioning(table, ds));
  std::vector<Demonstration> demos;
  for (int e : ValidationEpisodes(ds, TrainingEpisodes(ds),
                                  o.validation_demos_per_level)) {
    const auto row = table.Row(e);
    demos.push_back({e, ds.episodes[e].level, ds.episodes[e].ret,
                     std::vector<float>(row.begin(), row.end())});
  }
  if (demos.empty())
    return absl::InvalidArgumentError("the dataset has no training episodes");
  VTE_ASSIGN_OR_RETURN(
      const ObsStandardizer standardize,
      ObsStandardizer::Create(
          info.standardize_observations() ? &info.observation_stats() : nullptr,
          info.obs_dim()));
  VTE_ASSIGN_OR_RETURN(auto actors, SavedActors(o.run_dir));
  if (o.every > 0) {
    actors.erase(
        std::remove_if(actors.begin(), actors.end(),
                       [&](const auto& a) { return a.first % o.every != 0; }),
        actors.end());
  }
  if (actors.empty()) {
    return absl::NotFoundError(absl::StrCat(
        o.run_dir, "/actors holds no actor-<step>.pt",
        o.every > 0 ? absl::StrCat(" at a multiple of ", o.every) : ""));
  }

  IqActorSelection best;
  std::string best_path;
  ProgressLine progress(absl::StrCat("iq-select ", info.env_id()),
                        static_cast<int64_t>(actors.size()));
  for (size_t i = 0; i < actors.size(); ++i) {
    const auto& [step, path] = actors[i];
    VTE_ASSIGN_OR_RETURN(
        SquashedGaussianActor actor,
        LoadActor(path, info.obs_dim() + info.cond_dim(), info.act_dim(),
                  info.hidden_layers(), info.hidden_width()));
    VTE_ASSIGN_OR_RETURN(
        const double score,
        ValidationImitationError(info.env_id(), demos,
                                 static_cast<int>(ds.attrs.level_names.size()),
                                 standardize, actor));
    best.scores.emplace_back(step, score);
    if (best.step < 0 || score < best.score) {
      best.step = step;
      best.score = score;
      best_path = path;
    }
    if (o.progress) {
      progress.Update(
          static_cast<int64_t>(i + 1),
          absl::StrFormat("step %lld %.1f%% | best %lld %.1f%%",
                          static_cast<long long>(step), 100 * score,
                          static_cast<long long>(best.step), 100 * best.score));
    }
  }
  if (o.progress) progress.Finish();

  {
    const std::string csv_path = o.run_dir + "/actor_selection.csv";
    if (FileExists(csv_path))
      VTE_RETURN_IF_ERROR(CsvWriter::TruncateAfter(csv_path, 0));
    VTE_ASSIGN_OR_RETURN(
        auto csv, CsvWriter::Open(csv_path, {"step", "validation_error"}));
    for (const auto& [step, score] : best.scores)
      VTE_RETURN_IF_ERROR(csv->Append({static_cast<double>(step), score}));
  }
  VTE_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(best_path));
  VTE_RETURN_IF_ERROR(
      WriteFileAtomically(o.run_dir + "/selected_policy.pt", bytes));
  return best;
}

}  // namespace vte
