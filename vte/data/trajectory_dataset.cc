#include "vte/data/trajectory_dataset.h"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "vte/data/hdf5_io.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

constexpr char kFormat[] = "vte-trajectories";
constexpr int64_t kFormatVersion = 1;
constexpr double kReturnTolerance = 1e-3;

// Same code, message prefixed with "<prefix>: ".
absl::Status Prefixed(absl::string_view prefix, const absl::Status& s) {
  if (s.ok()) return s;
  return absl::Status(s.code(), absl::StrCat(prefix, ": ", s.message()));
}

bool ReturnMatches(double stored, double sum) {
  return std::abs(stored - sum) <=
         kReturnTolerance * std::max(1.0, std::abs(sum));
}

double SumOf(absl::Span<const float> values) {
  double sum = 0.0;
  for (float v : values) sum += v;
  return sum;
}

// Index of the first non-finite value, or -1.
int64_t FirstNonFinite(absl::Span<const float> values) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return static_cast<int64_t>(i);
  }
  return -1;
}

std::string DescribeValue(float v) {
  if (std::isnan(v)) return "NaN";
  return v > 0 ? "+inf" : "-inf";
}

// Episode containing `step` (episodes already checked to tile [0, N)).
int EpisodeOf(const std::vector<EpisodeInfo>& episodes, int64_t step) {
  auto it = std::upper_bound(
      episodes.begin(), episodes.end(), step,
      [](int64_t s, const EpisodeInfo& e) { return s < e.start; });
  return static_cast<int>(it - episodes.begin()) - 1;
}

// Appends to `lines` (newline-separated) the lines of `more` it lacks.
void MergeLines(std::string* lines, const std::string& more) {
  for (absl::string_view line : absl::StrSplit(more, '\n', absl::SkipEmpty())) {
    bool present = false;
    for (absl::string_view have : absl::StrSplit(*lines, '\n')) {
      if (have == line) present = true;
    }
    if (!present) {
      if (!lines->empty()) lines->push_back('\n');
      absl::StrAppend(lines, line);
    }
  }
}

template <typename T>
void AppendTo(std::vector<T>* to, absl::Span<const T> from) {
  to->insert(to->end(), from.begin(), from.end());
}

absl::Span<const float> Rows(const std::vector<float>& v, int64_t start,
                             int64_t length, int dim) {
  const int64_t begin = start * dim;
  const int64_t count = length * dim;
  if (start < 0 || length < 0 || dim <= 0 ||
      begin + count > static_cast<int64_t>(v.size())) {
    return {};
  }
  return absl::MakeConstSpan(v).subspan(static_cast<size_t>(begin),
                                        static_cast<size_t>(count));
}

// ---- Writing ----------------------------------------------------------------

absl::Status WriteContents(const std::string& file_path,
                           const TrajectoryDataset& ds) {
  namespace h5 = hdf5;
  VTE_ASSIGN_OR_RETURN(h5::Handle file, h5::CreateFile(file_path));
  const hid_t root = file.get();
  const DatasetAttributes& a = ds.attrs;
  const std::string created =
      a.created.empty() ? absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::Now(),
                                           absl::UTCTimeZone())
                        : a.created;
  VTE_RETURN_IF_ERROR(h5::WriteStringAttribute(root, "format", kFormat));
  VTE_RETURN_IF_ERROR(
      h5::WriteIntAttribute(root, "format_version", kFormatVersion));
  VTE_RETURN_IF_ERROR(h5::WriteStringAttribute(root, "env_id", a.env_id));
  VTE_RETURN_IF_ERROR(h5::WriteIntAttribute(root, "obs_dim", a.obs_dim));
  VTE_RETURN_IF_ERROR(h5::WriteIntAttribute(root, "act_dim", a.act_dim));
  VTE_RETURN_IF_ERROR(
      h5::WriteStringArrayAttribute(root, "level_names", a.level_names));
  VTE_RETURN_IF_ERROR(h5::WriteStringAttribute(root, "creator", a.creator));
  VTE_RETURN_IF_ERROR(
      h5::WriteStringAttribute(root, "git_commit", a.git_commit));
  VTE_RETURN_IF_ERROR(h5::WriteStringAttribute(root, "created", created));

  const hsize_t n = static_cast<hsize_t>(ds.num_steps());
  const hsize_t obs_dims[2] = {n, static_cast<hsize_t>(a.obs_dim)};
  const hsize_t act_dims[2] = {n, static_cast<hsize_t>(a.act_dim)};
  VTE_RETURN_IF_ERROR(
      h5::WriteArray(root, "observations", ds.observations, obs_dims));
  VTE_RETURN_IF_ERROR(h5::WriteArray(root, "next_observations",
                                     ds.next_observations, obs_dims));
  VTE_RETURN_IF_ERROR(h5::WriteArray(root, "actions", ds.actions, act_dims));
  VTE_RETURN_IF_ERROR(h5::WriteArray(root, "rewards", ds.rewards, {n}));
  VTE_RETURN_IF_ERROR(h5::WriteArray(root, "terminals", ds.terminals, {n}));
  VTE_RETURN_IF_ERROR(h5::WriteArray(root, "timeouts", ds.timeouts, {n}));

  const size_t e = ds.episodes.size();
  std::vector<int64_t> start(e), length(e), seed(e);
  std::vector<double> ret(e);
  std::vector<int32_t> level(e);
  std::vector<uint8_t> split(e);
  std::vector<std::string> policy(e);
  for (size_t i = 0; i < e; ++i) {
    const EpisodeInfo& ep = ds.episodes[i];
    start[i] = ep.start;
    length[i] = ep.length;
    seed[i] = ep.seed;
    ret[i] = ep.ret;
    level[i] = ep.level;
    split[i] = ep.split;
    policy[i] = ep.policy;
  }
  {
    VTE_ASSIGN_OR_RETURN(h5::Handle group, h5::CreateGroup(root, "episodes"));
    const hid_t g = group.get();
    const hsize_t dims[1] = {static_cast<hsize_t>(e)};
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "start", start, dims));
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "length", length, dims));
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "return", ret, dims));
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "level", level, dims));
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "split", split, dims));
    VTE_RETURN_IF_ERROR(h5::WriteArray(g, "seed", seed, dims));
    VTE_RETURN_IF_ERROR(h5::WriteStringArray(g, "policy", policy));
    VTE_RETURN_IF_ERROR(group.Close());
  }
  return file.Close();
}

// ---- Reading ----------------------------------------------------------------

// Reads a 1-D array of `expected_n` entries (or any length if -1) and
// returns its length.
template <typename T>
absl::StatusOr<int64_t> ReadColumn(hid_t root, const char* name,
                                   int64_t expected_n,
                                   const char* expected_from,
                                   std::vector<T>* out) {
  std::vector<hsize_t> dims;
  VTE_RETURN_IF_ERROR(hdf5::ReadArray(root, name, 1, &dims, out));
  const int64_t n = static_cast<int64_t>(dims[0]);
  if (expected_n >= 0 && n != expected_n) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": ", n, " entries but ", expected_from, " has ", expected_n));
  }
  return n;
}

absl::Status ReadMatrix(hid_t root, const char* name, int cols,
                        const char* cols_attr, int64_t expected_n,
                        std::vector<float>* out, int64_t* n) {
  std::vector<hsize_t> dims;
  VTE_RETURN_IF_ERROR(hdf5::ReadArray(root, name, 2, &dims, out));
  if (dims[1] != static_cast<hsize_t>(cols)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": shape (", dims[0],
                                                   ", ", dims[1], ") but ",
                                                   cols_attr, " = ", cols));
  }
  *n = static_cast<int64_t>(dims[0]);
  if (expected_n >= 0 && *n != expected_n) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": ", *n, " steps but observations has ", expected_n));
  }
  return absl::OkStatus();
}

absl::StatusOr<int> ReadDimAttribute(hid_t root, const char* name) {
  VTE_ASSIGN_OR_RETURN(int64_t v, hdf5::ReadIntAttribute(root, name));
  if (v <= 0 || v > std::numeric_limits<int>::max()) {
    return absl::InvalidArgumentError(
        absl::StrCat("attribute '", name, "' = ", v, ", must be positive"));
  }
  return static_cast<int>(v);
}

absl::StatusOr<std::string> ReadOptionalString(hid_t root, const char* name) {
  if (!hdf5::HasAttribute(root, name)) return std::string();
  return hdf5::ReadStringAttribute(root, name);
}

// Reads everything; messages are relative to the file (no path).
absl::StatusOr<TrajectoryDataset> ReadContents(const std::string& path) {
  namespace h5 = hdf5;
  VTE_ASSIGN_OR_RETURN(h5::Handle file, h5::OpenFile(path, /*writable=*/false));
  const hid_t root = file.get();
  if (!h5::HasAttribute(root, "format")) {
    return absl::InvalidArgumentError(absl::StrCat(
        "not a ", kFormat, " file: root attribute 'format' is missing"));
  }
  VTE_ASSIGN_OR_RETURN(std::string format,
                       h5::ReadStringAttribute(root, "format"));
  if (format != kFormat) {
    return absl::InvalidArgumentError(absl::StrCat(
        "attribute 'format' is '", format, "', expected '", kFormat, "'"));
  }
  VTE_ASSIGN_OR_RETURN(int64_t version,
                       h5::ReadIntAttribute(root, "format_version"));
  if (version != kFormatVersion) {
    return absl::InvalidArgumentError(absl::StrCat(
        "format_version ", version, " is not supported (this build reads ",
        kFormat, " format_version ", kFormatVersion, ")"));
  }

  TrajectoryDataset ds;
  DatasetAttributes& a = ds.attrs;
  VTE_ASSIGN_OR_RETURN(a.env_id, h5::ReadStringAttribute(root, "env_id"));
  VTE_ASSIGN_OR_RETURN(a.obs_dim, ReadDimAttribute(root, "obs_dim"));
  VTE_ASSIGN_OR_RETURN(a.act_dim, ReadDimAttribute(root, "act_dim"));
  if (h5::HasAttribute(root, "level_names")) {
    VTE_ASSIGN_OR_RETURN(a.level_names,
                         h5::ReadStringArrayAttribute(root, "level_names"));
  }
  VTE_ASSIGN_OR_RETURN(a.creator, ReadOptionalString(root, "creator"));
  VTE_ASSIGN_OR_RETURN(a.git_commit, ReadOptionalString(root, "git_commit"));
  VTE_ASSIGN_OR_RETURN(a.created, ReadOptionalString(root, "created"));

  int64_t n = -1;
  int64_t m = -1;
  VTE_RETURN_IF_ERROR(ReadMatrix(root, "observations", a.obs_dim, "obs_dim", -1,
                                 &ds.observations, &n));
  VTE_RETURN_IF_ERROR(ReadMatrix(root, "next_observations", a.obs_dim,
                                 "obs_dim", n, &ds.next_observations, &m));
  VTE_RETURN_IF_ERROR(
      ReadMatrix(root, "actions", a.act_dim, "act_dim", n, &ds.actions, &m));
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "rewards", n, "observations", &ds.rewards).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "terminals", n, "observations", &ds.terminals).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "timeouts", n, "observations", &ds.timeouts).status());

  if (!h5::HasLink(root, "episodes")) {
    return absl::InvalidArgumentError("group 'episodes' is missing");
  }
  std::vector<int64_t> start, length, seed;
  std::vector<double> ret;
  std::vector<int32_t> level;
  std::vector<uint8_t> split;
  VTE_ASSIGN_OR_RETURN(const int64_t e,
                       ReadColumn(root, "episodes/start", -1, "", &start));
  constexpr char kStart[] = "episodes/start";
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "episodes/length", e, kStart, &length).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "episodes/return", e, kStart, &ret).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "episodes/level", e, kStart, &level).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "episodes/split", e, kStart, &split).status());
  VTE_RETURN_IF_ERROR(
      ReadColumn(root, "episodes/seed", e, kStart, &seed).status());
  VTE_ASSIGN_OR_RETURN(std::vector<std::string> policy,
                       h5::ReadStringArray(root, "episodes/policy"));
  if (static_cast<int64_t>(policy.size()) != e) {
    return absl::InvalidArgumentError(
        absl::StrCat("episodes/policy: ", policy.size(),
                     " entries but episodes/start has ", e));
  }
  ds.episodes.resize(static_cast<size_t>(e));
  for (size_t i = 0; i < ds.episodes.size(); ++i) {
    EpisodeInfo& ep = ds.episodes[i];
    ep.start = start[i];
    ep.length = length[i];
    ep.ret = ret[i];
    ep.level = level[i];
    ep.split = split[i];
    ep.seed = seed[i];
    ep.policy = std::move(policy[i]);
  }
  VTE_RETURN_IF_ERROR(file.Close());
  return ds;
}

// Whether the HDF5 signature is where HDF5 looks for it: at byte 0 or, after
// a user block, at 512, 1024, 2048, ... (what H5Fis_hdf5 checks, without
// taking HDF5's file lock, which some network file systems refuse).
bool HasHdf5Signature(const std::string& path, uint64_t size) {
  static constexpr char kSignature[8] = {'\x89', 'H',  'D',    'F',
                                         '\r',   '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  for (uint64_t at = 0; in && at + sizeof(kSignature) <= size;
       at = at == 0 ? 512 : at * 2) {
    char buf[sizeof(kSignature)];
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(buf, sizeof(buf))) return false;
    if (std::equal(buf, buf + sizeof(buf), kSignature)) return true;
  }
  return false;
}

// ---- Summary ----------------------------------------------------------------

struct LevelStats {
  std::string name;
  int episodes = 0;
  int64_t steps = 0;
  double ret_sum = 0.0, ret_sq = 0.0;
  double ret_min = std::numeric_limits<double>::infinity();
  double ret_max = -std::numeric_limits<double>::infinity();
  int64_t len_min = std::numeric_limits<int64_t>::max();
  int64_t len_max = 0;
  int train = 0, held_out = 0;

  void Add(const EpisodeInfo& e) {
    ++episodes;
    steps += e.length;
    ret_sum += e.ret;
    ret_sq += e.ret * e.ret;
    ret_min = std::min(ret_min, e.ret);
    ret_max = std::max(ret_max, e.ret);
    len_min = std::min(len_min, e.length);
    len_max = std::max(len_max, e.length);
    (e.split == 0 ? train : held_out) += 1;
  }
};

}  // namespace

// ---- TrajectoryDataset
// --------------------------------------------------------

absl::Status TrajectoryDataset::AppendEpisode(
    absl::Span<const float> obs, absl::Span<const float> next_obs,
    absl::Span<const float> actions, absl::Span<const float> rewards,
    absl::Span<const uint8_t> terminals, absl::Span<const uint8_t> timeouts,
    EpisodeInfo meta) {
  if (attrs.obs_dim <= 0 || attrs.act_dim <= 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("AppendEpisode: set attrs.obs_dim and attrs.act_dim (now ",
                     attrs.obs_dim, ", ", attrs.act_dim, ") first"));
  }
  const int64_t len = meta.length;
  if (len <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("AppendEpisode: length = ", len, ", must be positive"));
  }
  auto check_size = [&](const char* field, size_t size, int64_t dim) {
    if (static_cast<int64_t>(size) == len * dim) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(
        "AppendEpisode: ", field, " has ", size, " values, expected ",
        len * dim, " (length ", len, " x ", dim, ")"));
  };
  VTE_RETURN_IF_ERROR(check_size("obs", obs.size(), attrs.obs_dim));
  VTE_RETURN_IF_ERROR(check_size("next_obs", next_obs.size(), attrs.obs_dim));
  VTE_RETURN_IF_ERROR(check_size("actions", actions.size(), attrs.act_dim));
  VTE_RETURN_IF_ERROR(check_size("rewards", rewards.size(), 1));
  VTE_RETURN_IF_ERROR(check_size("terminals", terminals.size(), 1));
  VTE_RETURN_IF_ERROR(check_size("timeouts", timeouts.size(), 1));
  const struct {
    const char* name;
    absl::Span<const float> values;
    int dim;
  } float_fields[] = {{"obs", obs, attrs.obs_dim},
                      {"next_obs", next_obs, attrs.obs_dim},
                      {"actions", actions, attrs.act_dim},
                      {"rewards", rewards, 1}};
  for (const auto& f : float_fields) {
    const int64_t bad = FirstNonFinite(f.values);
    if (bad >= 0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "AppendEpisode: ", f.name, " at step ", bad / f.dim,
          f.dim > 1 ? absl::StrCat(", component ", bad % f.dim) : std::string(),
          " is ", DescribeValue(f.values[bad])));
    }
  }
  for (const auto& [name, flags] :
       {std::pair{"terminals", terminals}, std::pair{"timeouts", timeouts}}) {
    for (size_t t = 0; t < flags.size(); ++t) {
      if (flags[t] > 1) {
        return absl::InvalidArgumentError(
            absl::StrCat("AppendEpisode: ", name, " at step ", t, " = ",
                         static_cast<int>(flags[t]), ", must be 0 or 1"));
      }
    }
  }
  if (meta.level < -1 ||
      meta.level >= static_cast<int>(attrs.level_names.size())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "AppendEpisode: level = ", meta.level, ", must be in [-1, ",
        attrs.level_names.size(), ") (the number of level_names)"));
  }
  if (meta.split > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("AppendEpisode: split = ", static_cast<int>(meta.split),
                     ", must be 0 (train) or 1 (held-out)"));
  }
  const double sum = SumOf(rewards);
  if (std::isnan(meta.ret)) {
    meta.ret = sum;
  } else if (!ReturnMatches(meta.ret, sum)) {
    return absl::InvalidArgumentError(
        absl::StrCat("AppendEpisode: ret = ", meta.ret,
                     " does not match the sum of rewards ", sum,
                     " (pass NaN to have it computed)"));
  }
  meta.start = num_steps();
  AppendTo(&observations, obs);
  AppendTo(&next_observations, next_obs);
  AppendTo(&this->actions, actions);
  AppendTo(&this->rewards, rewards);
  AppendTo(&this->terminals, terminals);
  AppendTo(&this->timeouts, timeouts);
  episodes.push_back(std::move(meta));
  return absl::OkStatus();
}

absl::Status TrajectoryDataset::Merge(const TrajectoryDataset& other) {
  if (&other == this) {
    const TrajectoryDataset copy = other;
    return Merge(copy);
  }
  VTE_RETURN_IF_ERROR(other.Validate("Merge: the dataset merged in"));
  if (episodes.empty() && num_steps() == 0 && attrs.env_id.empty()) {
    attrs = other.attrs;
  } else {
    if (attrs.env_id != other.attrs.env_id) {
      return absl::InvalidArgumentError(
          absl::StrCat("Merge: env_id '", other.attrs.env_id,
                       "' differs from '", attrs.env_id, "'"));
    }
    if (attrs.obs_dim != other.attrs.obs_dim ||
        attrs.act_dim != other.attrs.act_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat("Merge: obs_dim/act_dim ", other.attrs.obs_dim, "/",
                       other.attrs.act_dim, " differ from ", attrs.obs_dim, "/",
                       attrs.act_dim));
    }
    if (attrs.level_names != other.attrs.level_names) {
      return absl::InvalidArgumentError(absl::StrCat(
          "Merge: level_names [", absl::StrJoin(other.attrs.level_names, ", "),
          "] differ from [", absl::StrJoin(attrs.level_names, ", "), "]"));
    }
    MergeLines(&attrs.creator, other.attrs.creator);
    MergeLines(&attrs.git_commit, other.attrs.git_commit);
  }
  const int64_t offset = num_steps();
  AppendTo(&observations, absl::MakeConstSpan(other.observations));
  AppendTo(&next_observations, absl::MakeConstSpan(other.next_observations));
  AppendTo(&actions, absl::MakeConstSpan(other.actions));
  AppendTo(&rewards, absl::MakeConstSpan(other.rewards));
  AppendTo(&terminals, absl::MakeConstSpan(other.terminals));
  AppendTo(&timeouts, absl::MakeConstSpan(other.timeouts));
  episodes.reserve(episodes.size() + other.episodes.size());
  for (EpisodeInfo e : other.episodes) {
    e.start += offset;
    episodes.push_back(std::move(e));
  }
  return absl::OkStatus();
}

absl::Span<const float> TrajectoryDataset::EpisodeObservations(int i) const {
  if (i < 0 || i >= num_episodes()) return {};
  return Rows(observations, episodes[i].start, episodes[i].length,
              attrs.obs_dim);
}

absl::Span<const float> TrajectoryDataset::EpisodeActions(int i) const {
  if (i < 0 || i >= num_episodes()) return {};
  return Rows(actions, episodes[i].start, episodes[i].length, attrs.act_dim);
}

absl::Span<const float> TrajectoryDataset::EpisodeRewards(int i) const {
  if (i < 0 || i >= num_episodes()) return {};
  return Rows(rewards, episodes[i].start, episodes[i].length, 1);
}

absl::Status TrajectoryDataset::Validate(absl::string_view source) const {
  auto fail = [&](auto&&... parts) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", parts...));
  };
  if (attrs.obs_dim <= 0)
    return fail("obs_dim = ", attrs.obs_dim, ", must be positive");
  if (attrs.act_dim <= 0)
    return fail("act_dim = ", attrs.act_dim, ", must be positive");

  // Shapes: every step array has N = rewards.size() rows.
  const int64_t n = num_steps();
  const struct {
    const char* name;
    size_t size;
    int dim;
  } arrays[] = {{"observations", observations.size(), attrs.obs_dim},
                {"next_observations", next_observations.size(), attrs.obs_dim},
                {"actions", actions.size(), attrs.act_dim},
                {"terminals", terminals.size(), 1},
                {"timeouts", timeouts.size(), 1}};
  for (const auto& arr : arrays) {
    if (static_cast<int64_t>(arr.size) != n * arr.dim) {
      return fail(arr.name, ": ", arr.size, " values, expected ", n * arr.dim,
                  " (", n, " steps from rewards x ", arr.dim, ")");
    }
  }

  // Episode offsets tile [0, N).
  int64_t end = 0;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeInfo& e = episodes[i];
    if (e.length <= 0) {
      return fail("episodes/length[", i, "] = ", e.length,
                  ", must be positive");
    }
    if (e.start != end) {
      if (i == 0) {
        return fail("episodes/start[0] = ", e.start,
                    ", expected 0 (episodes must cover every step)");
      }
      if (e.start < end) {
        return fail("episodes/start[", i, "] = ", e.start, " overlaps episode ",
                    i - 1, ", which ends at step ", end,
                    " (episodes must be sorted and contiguous)");
      }
      return fail("episodes/start[", i, "] = ", e.start, " leaves steps [", end,
                  ", ", e.start,
                  ") outside any episode (episodes must be contiguous)");
    }
    if (e.length > n - e.start) {
      return fail("episodes/length[", i, "] = ", e.length,
                  " runs past the last step (start ", e.start, ", ", n,
                  " steps)");
    }
    end = e.start + e.length;
  }
  if (end != n) {
    return fail("episodes cover steps [0, ", end, ") but the step arrays have ",
                n, " steps");
  }

  // Finite values.
  const struct {
    const char* name;
    const std::vector<float>& values;
    int dim;
  } float_arrays[] = {{"observations", observations, attrs.obs_dim},
                      {"next_observations", next_observations, attrs.obs_dim},
                      {"actions", actions, attrs.act_dim},
                      {"rewards", rewards, 1}};
  for (const auto& arr : float_arrays) {
    const int64_t bad = FirstNonFinite(arr.values);
    if (bad < 0) continue;
    const int64_t step = bad / arr.dim;
    const int ep = EpisodeOf(episodes, step);
    return fail(
        arr.name, "[", step, "]",
        arr.dim > 1 ? absl::StrCat("[", bad % arr.dim, "]") : std::string(),
        " is ", DescribeValue(arr.values[bad]), " (episode ", ep, ", step ",
        step - episodes[ep].start, ")");
  }
  for (const auto& [name, flags] :
       {std::pair{"terminals", &terminals}, std::pair{"timeouts", &timeouts}}) {
    for (size_t t = 0; t < flags->size(); ++t) {
      if ((*flags)[t] > 1) {
        return fail(name, "[", t, "] = ", static_cast<int>((*flags)[t]),
                    ", must be 0 or 1");
      }
    }
  }

  // Per-episode metadata.
  const int num_levels = static_cast<int>(attrs.level_names.size());
  for (size_t i = 0; i < episodes.size(); ++i) {
    if (episodes[i].level < -1 || episodes[i].level >= num_levels) {
      return fail("episodes/level[", i, "] = ", episodes[i].level,
                  ", must be in [-1, ", num_levels, ") (", num_levels,
                  " level_names)");
    }
  }
  for (size_t i = 0; i < episodes.size(); ++i) {
    if (episodes[i].split > 1) {
      return fail("episodes/split[", i,
                  "] = ", static_cast<int>(episodes[i].split),
                  ", must be 0 (train) or 1 (held-out)");
    }
  }
  for (size_t i = 0; i < episodes.size(); ++i) {
    const double sum = SumOf(EpisodeRewards(static_cast<int>(i)));
    if (!ReturnMatches(episodes[i].ret, sum)) {
      return fail("episodes/return[", i, "] = ", episodes[i].ret,
                  " does not match the sum of its rewards, ", sum,
                  " (tolerance 1e-3 relative)");
    }
  }
  return absl::OkStatus();
}

// ---- Files
// --------------------------------------------------------------------

absl::StatusOr<TrajectoryDataset> ReadDataset(const std::string& path) {
  hdf5::QuietErrors();
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  }
  if (st.st_size == 0) {
    return absl::DataLossError(
        absl::StrCat(path, ": file is empty (truncated?)"));
  }
  if (!HasHdf5Signature(path, static_cast<uint64_t>(st.st_size))) {
    return absl::InvalidArgumentError(
        absl::StrCat(path,
                     ": not an HDF5 file (no HDF5 signature: truncated, or "
                     "another format)"));
  }
  absl::StatusOr<TrajectoryDataset> ds = ReadContents(path);
  if (!ds.ok()) return Prefixed(path, ds.status());
  VTE_RETURN_IF_ERROR(ds->Validate(path));
  return ds;
}

absl::Status WriteDataset(const std::string& path,
                          const TrajectoryDataset& ds) {
  hdf5::QuietErrors();
  if (absl::Status s = ds.Validate(path); !s.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("not writing ", s.message()));
  }
  const std::string tmp = TemporaryPathFor(path);
  absl::Status s = Prefixed(tmp, WriteContents(tmp, ds));
  if (s.ok()) s = CommitTemporaryFile(tmp, path);
  if (!s.ok()) {
    std::remove(tmp.c_str());
    return Prefixed(absl::StrCat("writing ", path), s);
  }
  return absl::OkStatus();
}

absl::Status AppendToDataset(const std::string& path,
                             const TrajectoryDataset& more) {
  TrajectoryDataset merged;
  if (FileExists(path)) {
    absl::StatusOr<TrajectoryDataset> existing = ReadDataset(path);
    if (!existing.ok()) {
      return absl::Status(
          existing.status().code(),
          absl::StrCat("not appending to ", existing.status().message()));
    }
    merged = *std::move(existing);
  }
  VTE_RETURN_IF_ERROR(Prefixed(path, merged.Merge(more)));
  return WriteDataset(path, merged);
}

std::string SummarizeDataset(const TrajectoryDataset& ds) {
  const DatasetAttributes& a = ds.attrs;
  std::vector<LevelStats> levels(a.level_names.size() + 1);  // last: unknown
  for (size_t i = 0; i < a.level_names.size(); ++i)
    levels[i].name = a.level_names[i];
  levels.back().name = "(unknown)";
  LevelStats all;
  all.name = "all";
  for (const EpisodeInfo& e : ds.episodes) {
    const bool known =
        e.level >= 0 && e.level < static_cast<int>(a.level_names.size());
    levels[known ? e.level : levels.size() - 1].Add(e);
    all.Add(e);
  }
  if (levels.back().episodes == 0) levels.pop_back();
  levels.push_back(all);

  std::string out = absl::StrFormat(
      "%s: obs_dim %d, act_dim %d, %d episodes, %d steps, %d levels\n",
      a.env_id.empty() ? "(no env_id)" : a.env_id, a.obs_dim, a.act_dim,
      ds.num_episodes(), ds.num_steps(), a.level_names.size());
  absl::StrAppend(&out, "created ", a.created.empty() ? "?" : a.created,
                  ", git ",
                  a.git_commit.empty()
                      ? "?"
                      : absl::StrJoin(absl::StrSplit(a.git_commit, '\n'), ", "),
                  "\n");
  for (absl::string_view line :
       absl::StrSplit(a.creator, '\n', absl::SkipEmpty())) {
    absl::StrAppend(&out, "creator: ", line, "\n");
  }
  size_t width = 5;
  for (const LevelStats& l : levels) width = std::max(width, l.name.size());
  auto pad = [&](const std::string& s) {
    return s + std::string(width - std::min(width, s.size()), ' ');
  };
  absl::StrAppendFormat(&out, "%s %8s %9s %22s %10s %10s %8s %6s %6s %7s %8s\n",
                        pad("level"), "episodes", "steps", "return mean +- std",
                        "min", "max", "len mean", "min", "max", "train",
                        "held-out");
  for (const LevelStats& l : levels) {
    if (l.episodes == 0) {
      absl::StrAppendFormat(
          &out, "%s %8d %9d %22s %10s %10s %8s %6s %6s %7d %8d\n", pad(l.name),
          0, 0, "-", "-", "-", "-", "-", "-", 0, 0);
      continue;
    }
    const double mean = l.ret_sum / l.episodes;
    const double var = std::max(0.0, l.ret_sq / l.episodes - mean * mean);
    absl::StrAppendFormat(
        &out, "%s %8d %9d %22s %10.2f %10.2f %8.1f %6d %6d %7d %8d\n",
        pad(l.name), l.episodes, l.steps,
        absl::StrFormat("%.2f +- %.2f", mean, std::sqrt(var)), l.ret_min,
        l.ret_max, static_cast<double>(l.steps) / l.episodes, l.len_min,
        l.len_max, l.train, l.held_out);
  }
  return out;
}

}  // namespace vte
