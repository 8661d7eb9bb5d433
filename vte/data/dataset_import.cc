#include "vte/data/dataset_import.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "vte/data/hdf5_io.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

// One episode as read from a foreign file, before it joins the dataset.
struct ForeignEpisode {
  std::vector<float> obs, next_obs, actions, rewards;
  std::vector<uint8_t> terminals, timeouts;
  std::string policy;  // where it came from: "<file>#<index>"
};

// Everything read from one source.
struct ForeignData {
  int obs_dim = 0, act_dim = 0;
  std::vector<ForeignEpisode> episodes;
};

absl::Status InFile(const std::string& path, const absl::Status& s) {
  return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
}

// A float array of rank `rank` (1: a vector, 2: rows x columns).
absl::Status ReadFloats(hid_t loc, const char* name, int rank,
                        std::vector<hsize_t>* dims, std::vector<float>* out) {
  VTE_RETURN_IF_ERROR(hdf5::ReadConvertedArray(loc, name, dims, out));
  if (static_cast<int>(dims->size()) != rank) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": expected ", rank, " dimension",
                     rank == 1 ? "" : "s", ", found ", dims->size()));
  }
  for (size_t i = 0; i < out->size(); ++i) {
    if (!std::isfinite((*out)[i])) {
      const size_t row = rank == 2 ? i / std::max<hsize_t>((*dims)[1], 1) : i;
      return absl::InvalidArgumentError(absl::StrCat(
          name, ": row ", row, " is not finite (", (*out)[i], ")"));
    }
  }
  return absl::OkStatus();
}

// A 1-D flag array of 0s and 1s.
absl::Status ReadFlags(hid_t loc, const char* name, std::vector<uint8_t>* out) {
  std::vector<hsize_t> dims;
  std::vector<double> values;
  VTE_RETURN_IF_ERROR(hdf5::ReadConvertedArray(loc, name, &dims, &values));
  if (dims.size() != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": expected 1 dimension, found ", dims.size()));
  }
  out->resize(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i] != 0.0 && values[i] != 1.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          name, ": row ", i, " is ", values[i], ", expected 0 or 1"));
    }
    (*out)[i] = static_cast<uint8_t>(values[i]);
  }
  return absl::OkStatus();
}

absl::Status SameRows(const char* name, size_t rows, const char* reference,
                      size_t expected) {
  if (rows == expected) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(name, " has ", rows, " rows, ", reference, " ", expected));
}

absl::StatusOr<ForeignData> ReadD4rl(const std::string& path) {
  VTE_ASSIGN_OR_RETURN(hdf5::Handle file, hdf5::OpenFile(path, false));
  const hid_t root = file.get();
  ForeignData out;
  std::vector<hsize_t> od, ad, rd, nd;
  std::vector<float> obs, act, rew, next;
  std::vector<uint8_t> term, tout;
  VTE_RETURN_IF_ERROR(ReadFloats(root, "observations", 2, &od, &obs));
  VTE_RETURN_IF_ERROR(ReadFloats(root, "actions", 2, &ad, &act));
  VTE_RETURN_IF_ERROR(ReadFloats(root, "rewards", 1, &rd, &rew));
  VTE_RETURN_IF_ERROR(ReadFlags(root, "terminals", &term));
  VTE_RETURN_IF_ERROR(ReadFlags(root, "timeouts", &tout));
  const size_t n = od[0];
  out.obs_dim = static_cast<int>(od[1]);
  out.act_dim = static_cast<int>(ad[1]);
  VTE_RETURN_IF_ERROR(SameRows("actions", ad[0], "observations", n));
  VTE_RETURN_IF_ERROR(SameRows("rewards", rd[0], "observations", n));
  VTE_RETURN_IF_ERROR(SameRows("terminals", term.size(), "observations", n));
  VTE_RETURN_IF_ERROR(SameRows("timeouts", tout.size(), "observations", n));
  const bool has_next = hdf5::HasLink(root, "next_observations");
  if (has_next) {
    VTE_RETURN_IF_ERROR(ReadFloats(root, "next_observations", 2, &nd, &next));
    VTE_RETURN_IF_ERROR(
        SameRows("next_observations", nd[0], "observations", n));
    if (nd[1] != od[1]) {
      return absl::InvalidArgumentError(absl::StrCat(
          "next_observations has ", nd[1], " columns, observations ", od[1]));
    }
  }
  if (n == 0) return absl::InvalidArgumentError("observations: no rows");
  const size_t O = out.obs_dim, A = out.act_dim;
  size_t start = 0;
  for (size_t t = 0; t < n; ++t) {
    if (!term[t] && !tout[t]) continue;
    // steps start..t are one episode
    ForeignEpisode e;
    e.obs.assign(obs.begin() + start * O, obs.begin() + (t + 1) * O);
    if (has_next) {
      e.next_obs.assign(next.begin() + start * O, next.begin() + (t + 1) * O);
    } else {
      e.next_obs.assign(e.obs.begin() + O, e.obs.end());
      e.next_obs.insert(e.next_obs.end(), e.obs.end() - O, e.obs.end());
    }
    e.actions.assign(act.begin() + start * A, act.begin() + (t + 1) * A);
    e.rewards.assign(rew.begin() + start, rew.begin() + t + 1);
    e.terminals.assign(term.begin() + start, term.begin() + t + 1);
    e.timeouts.assign(tout.begin() + start, tout.begin() + t + 1);
    // a step both terminal and timed out ends by termination
    if (e.terminals.back()) e.timeouts.back() = 0;
    e.policy = absl::StrCat(path, "#", out.episodes.size());
    out.episodes.push_back(std::move(e));
    start = t + 1;
  }
  if (start != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "terminals / timeouts: steps ", start, " to ", n - 1,
        " end without a terminal or timeout flag (a cut episode?)"));
  }
  return out;
}

// episode_<k> groups of a Minari file, ordered by k.
absl::StatusOr<std::vector<std::pair<int64_t, std::string>>> MinariEpisodes(
    hid_t root) {
  std::vector<std::pair<int64_t, std::string>> names;
  H5G_info_t info;
  if (H5Gget_info(root, &info) < 0)
    return hdf5::Error(absl::StatusCode::kDataLoss, "cannot list the groups");
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char buf[256];
    const ssize_t len =
        H5Lget_name_by_idx(root, ".", H5_INDEX_NAME, H5_ITER_INC, i, buf,
                           sizeof(buf), H5P_DEFAULT);
    if (len <= 0) continue;
    const std::string name(buf, std::min<size_t>(len, sizeof(buf) - 1));
    absl::string_view rest = name;
    int64_t k = 0;
    if (absl::ConsumePrefix(&rest, "episode_") && absl::SimpleAtoi(rest, &k))
      names.emplace_back(k, name);
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) return absl::InvalidArgumentError("no episode_<k> groups");
  return names;
}

absl::StatusOr<ForeignData> ReadMinariEpisodes(const std::string& file) {
  VTE_ASSIGN_OR_RETURN(hdf5::Handle f, hdf5::OpenFile(file, false));
  VTE_ASSIGN_OR_RETURN(auto names, MinariEpisodes(f.get()));
  ForeignData out;
  for (const auto& [k, name] : names) {
    VTE_ASSIGN_OR_RETURN(hdf5::Handle g,
                         hdf5::OpenGroup(f.get(), name.c_str()));
    auto field = [&name](const absl::Status& s) {
      return absl::Status(s.code(), absl::StrCat(name, "/", s.message()));
    };
    std::vector<hsize_t> od, ad, rd;
    std::vector<float> obs, act, rew;
    ForeignEpisode e;
    if (auto s = ReadFloats(g.get(), "observations", 2, &od, &obs); !s.ok())
      return field(s);
    if (auto s = ReadFloats(g.get(), "actions", 2, &ad, &act); !s.ok())
      return field(s);
    if (auto s = ReadFloats(g.get(), "rewards", 1, &rd, &rew); !s.ok())
      return field(s);
    if (auto s = ReadFlags(g.get(), "terminations", &e.terminals); !s.ok())
      return field(s);
    if (auto s = ReadFlags(g.get(), "truncations", &e.timeouts); !s.ok())
      return field(s);
    const size_t T = ad[0];
    if (T == 0) return field(absl::InvalidArgumentError("actions: no rows"));
    for (const auto& [what, rows] :
         {std::pair<const char*, size_t>{"rewards", rd[0]},
          {"terminations", e.terminals.size()},
          {"truncations", e.timeouts.size()}}) {
      if (auto s = SameRows(what, rows, "actions", T); !s.ok()) return field(s);
    }
    if (od[0] != T + 1) {
      return field(absl::InvalidArgumentError(
          absl::StrCat("observations has ", od[0], " rows, expected ", T + 1,
                       " (one more than actions)")));
    }
    if (out.episodes.empty()) {
      out.obs_dim = static_cast<int>(od[1]);
      out.act_dim = static_cast<int>(ad[1]);
    } else if (od[1] != static_cast<hsize_t>(out.obs_dim) ||
               ad[1] != static_cast<hsize_t>(out.act_dim)) {
      return field(absl::InvalidArgumentError(absl::StrCat(
          "observations / actions have ", od[1], " / ", ad[1],
          " columns, the first episode ", out.obs_dim, " / ", out.act_dim)));
    }
    if (!e.terminals.back() && !e.timeouts.back()) {
      return field(absl::InvalidArgumentError(
          "terminations / truncations: the last step has neither flag"));
    }
    const size_t O = out.obs_dim;
    e.obs.assign(obs.begin(), obs.end() - O);
    e.next_obs.assign(obs.begin() + O, obs.end());
    e.actions = std::move(act);
    e.rewards = std::move(rew);
    if (e.terminals.back()) e.timeouts.back() = 0;
    e.policy = absl::StrCat(file, "#", name);
    out.episodes.push_back(std::move(e));
  }
  return out;
}

absl::StatusOr<ForeignData> ReadMinari(const std::string& dir) {
  const std::string file = (fs::path(dir) / "data" / "main_data.hdf5").string();
  if (!fs::exists(file)) {
    return absl::NotFoundError(absl::StrCat(
        dir, ": not a Minari dataset folder (no data/main_data.hdf5)"));
  }
  auto data = ReadMinariEpisodes(file);
  if (!data.ok()) return InFile(file, data.status());
  return data;
}

absl::StatusOr<ForeignData> ReadSource(const ImportSource& source) {
  if (source.format == ForeignFormat::kMinari) return ReadMinari(source.path);
  if (!fs::exists(source.path))
    return absl::NotFoundError(absl::StrCat(source.path, ": no such file"));
  auto data = ReadD4rl(source.path);
  if (!data.ok()) return InFile(source.path, data.status());
  return data;
}

}  // namespace

absl::StatusOr<ForeignFormat> ParseForeignFormat(const std::string& name) {
  if (name == "d4rl") return ForeignFormat::kD4rl;
  if (name == "minari") return ForeignFormat::kMinari;
  return absl::InvalidArgumentError(
      absl::StrCat("--from: '", name, "' is not d4rl or minari"));
}

absl::StatusOr<TrajectoryDataset> ImportTrajectories(
    const std::vector<ImportSource>& sources, const ImportOptions& options) {
  if (sources.empty())
    return absl::InvalidArgumentError("--from: no input given");
  if (options.env_id.empty())
    return absl::InvalidArgumentError("--env_id: empty");
  if (options.demos_per_level < 0)
    return absl::InvalidArgumentError("--demos_per_level: negative");
  hdf5::QuietErrors();
  TrajectoryDataset ds;
  ds.attrs.env_id = options.env_id;
  ds.attrs.creator = options.creator;
  // every source's episodes, with their level index (-1: unlabelled)
  std::vector<std::pair<int, ForeignEpisode>> all;
  for (const ImportSource& source : sources) {
    VTE_ASSIGN_OR_RETURN(ForeignData data, ReadSource(source));
    if (ds.attrs.obs_dim == 0) {
      ds.attrs.obs_dim = data.obs_dim;
      ds.attrs.act_dim = data.act_dim;
    } else if (data.obs_dim != ds.attrs.obs_dim ||
               data.act_dim != ds.attrs.act_dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          source.path, ": observations / actions have ", data.obs_dim, " / ",
          data.act_dim, " columns, ", sources[0].path, " ", ds.attrs.obs_dim,
          " / ", ds.attrs.act_dim));
    }
    int level = -1;
    if (!source.level.empty()) {
      auto& names = ds.attrs.level_names;
      auto it = std::find(names.begin(), names.end(), source.level);
      level = static_cast<int>(it - names.begin());
      if (it == names.end()) names.push_back(source.level);
    }
    for (ForeignEpisode& e : data.episodes)
      all.emplace_back(level, std::move(e));
  }
  // the last demos_per_level episodes of each level are held out
  std::map<int, int> remaining;
  for (const auto& [level, e] : all) ++remaining[level];
  for (const auto& [level, count] : remaining) {
    if (options.demos_per_level > 0 && count <= options.demos_per_level) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--demos_per_level ", options.demos_per_level, ": level ",
          level < 0 ? "(unlabelled)" : ds.attrs.level_names[level],
          " has only ", count, " episodes"));
    }
  }
  for (auto& [level, e] : all) {
    EpisodeInfo meta;
    meta.length = static_cast<int64_t>(e.rewards.size());
    meta.ret = std::numeric_limits<double>::quiet_NaN();
    meta.level = level;
    meta.split = remaining[level]-- <= options.demos_per_level ? 1 : 0;
    meta.policy = e.policy;
    if (auto s = ds.AppendEpisode(e.obs, e.next_obs, e.actions, e.rewards,
                                  e.terminals, e.timeouts, meta);
        !s.ok()) {
      return absl::Status(s.code(), absl::StrCat(e.policy, ": ", s.message()));
    }
  }
  VTE_RETURN_IF_ERROR(ds.Validate("import"));
  return ds;
}

}  // namespace vte
