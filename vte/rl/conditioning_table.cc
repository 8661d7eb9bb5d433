#include "vte/rl/conditioning_table.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "vte/util/csv_writer.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {

using v1::ModelManifest;

absl::StatusOr<ActConditioning> ParseActConditioning(absl::string_view name) {
  if (name == "embedding" || name == "EMBEDDING")
    return ModelManifest::EMBEDDING;
  if (name == "one_hot_level" || name == "ONE_HOT_LEVEL")
    return ModelManifest::ONE_HOT_LEVEL;
  return absl::InvalidArgumentError(absl::StrCat(
      "conditioning \"", name, "\" is neither embedding nor one_hot_level"));
}

std::string ActConditioningName(ActConditioning c) {
  switch (c) {
    case ModelManifest::EMBEDDING:
      return "embedding";
    case ModelManifest::ONE_HOT_LEVEL:
      return "one_hot_level";
    default:
      return "unspecified";
  }
}

absl::StatusOr<ActConditioning> ActConditioningOf(const ModelManifest& m) {
  if (m.act_conditioned_on() != ModelManifest::ACT_CONDITIONING_UNSPECIFIED)
    return m.act_conditioned_on();
  if (m.act_conditioning().empty()) return ModelManifest::EMBEDDING;
  auto parsed = ParseActConditioning(m.act_conditioning());
  if (!parsed.ok()) {
    return absl::UnimplementedError(
        absl::StrCat("act_conditioning \"", m.act_conditioning(),
                     "\" is not served (embedding or one_hot_level)"));
  }
  return parsed;
}

absl::StatusOr<ConditioningTable> OneHotLevelConditioning(
    const TrajectoryDataset& ds) {
  ConditioningTable t;
  t.kind = ModelManifest::ONE_HOT_LEVEL;
  t.dim = static_cast<int>(ds.attrs.level_names.size());
  if (t.dim == 0) {
    return absl::InvalidArgumentError(
        "one-hot level conditioning needs the dataset's level_names");
  }
  t.values.assign(static_cast<size_t>(ds.num_episodes()) * t.dim, 0.0f);
  for (int e = 0; e < ds.num_episodes(); ++e) {
    const int level = ds.episodes[e].level;
    if (level < 0 || level >= t.dim) {
      return absl::InvalidArgumentError(
          absl::StrCat("episode ", e,
                       " has no level; one-hot level conditioning needs one"));
    }
    t.values[static_cast<size_t>(e) * t.dim + level] = 1.0f;
  }
  return t;
}

absl::Status ValidateConditioning(const ConditioningTable& t,
                                  const TrajectoryDataset& ds) {
  if (t.kind != ModelManifest::EMBEDDING &&
      t.kind != ModelManifest::ONE_HOT_LEVEL) {
    return absl::InvalidArgumentError(
        absl::StrCat("conditioning kind ", static_cast<int>(t.kind),
                     " is neither EMBEDDING nor ONE_HOT_LEVEL"));
  }
  if (t.dim <= 0 ||
      t.values.size() != static_cast<size_t>(ds.num_episodes()) * t.dim) {
    return absl::InvalidArgumentError(
        absl::StrCat("conditioning has ", t.values.size(), " values, expected ",
                     ds.num_episodes(), " episodes x ", t.dim));
  }
  for (size_t i = 0; i < t.values.size(); ++i) {
    if (!std::isfinite(t.values[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          "conditioning of episode ", i / t.dim, " is not finite"));
    }
  }
  return absl::OkStatus();
}

absl::Status WriteConditioningCsv(const std::string& path,
                                  const TrajectoryDataset& ds,
                                  const ConditioningTable& table) {
  VTE_RETURN_IF_ERROR(ValidateConditioning(table, ds));
  std::string text = "episode,level,split,return";
  for (int d = 0; d < table.dim; ++d) absl::StrAppend(&text, ",c_", d);
  text += '\n';
  for (int e = 0; e < ds.num_episodes(); ++e) {
    const EpisodeInfo& ep = ds.episodes[e];
    absl::StrAppend(&text, e, ",", ep.level, ",", static_cast<int>(ep.split),
                    ",", absl::StrFormat("%.10g", ep.ret));
    // 9 significant digits round-trip a float exactly
    for (float v : table.Row(e))
      absl::StrAppend(&text, absl::StrFormat(",%.9g", v));
    text += '\n';
  }
  return WriteFileAtomically(path, text);
}

absl::StatusOr<ConditioningTable> ReadConditioningCsv(const std::string& path,
                                                      ActConditioning kind) {
  VTE_ASSIGN_OR_RETURN(CsvWriter::Table csv, CsvWriter::Read(path));
  ConditioningTable t;
  t.kind = kind;
  std::vector<int> cols;
  for (int d = 0;; ++d) {
    const int c = csv.Column(absl::StrCat("c_", d));
    if (c < 0) break;
    cols.push_back(c);
  }
  t.dim = static_cast<int>(cols.size());
  if (t.dim == 0) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no c_0 column"));
  }
  const int ep = csv.Column("episode");
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    if (ep < 0 || csv.rows[r][ep] != static_cast<double>(r)) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": row ", r, " is not episode ", r));
    }
    for (int c : cols) t.values.push_back(static_cast<float>(csv.rows[r][c]));
  }
  return t;
}

std::vector<int> DemonstrationEpisodes(const TrajectoryDataset& ds) {
  std::vector<int> out;
  for (int e = 0; e < ds.num_episodes(); ++e) {
    if (ds.episodes[e].split == 1) out.push_back(e);
  }
  return out;
}

std::vector<int> TrainingEpisodes(const TrajectoryDataset& ds) {
  std::vector<int> out;
  for (int e = 0; e < ds.num_episodes(); ++e) {
    if (ds.episodes[e].split == 0) out.push_back(e);
  }
  return out;
}

std::vector<int> ValidationEpisodes(const TrajectoryDataset& ds,
                                    const std::vector<int>& episodes,
                                    int per_level) {
  const int levels = static_cast<int>(ds.attrs.level_names.size());
  std::vector<int> taken(levels, 0), out;
  for (auto it = episodes.rbegin(); it != episodes.rend(); ++it) {
    const int lv = ds.episodes[*it].level;
    if (lv < 0 || lv >= levels || taken[lv] >= per_level) continue;
    ++taken[lv];
    out.push_back(*it);
  }
  return out;
}

}  // namespace vte
