#include "vte/serving/model_repository.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <set>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/time/clock.h"
#include "vte/serving/log.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/version_folders.h"

namespace vte::serving {
namespace {

namespace fs = std::filesystem;

bool IsValidModelName(absl::string_view name) {
  if (name.empty() || name.size() > 128) return false;
  for (char c : name) {
    if (!absl::ascii_isalnum(static_cast<unsigned char>(c)) && c != '_' &&
        c != '-' && c != '.') {
      return false;
    }
  }
  return name != "." && name != "..";
}

// Names, sizes and modification times of a folder's entries: a refused
// version is retried once this changes.
std::string Fingerprint(const std::string& dir) {
  std::vector<std::string> parts;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    std::error_code e1, e2;
    auto size = e.is_regular_file(e1) ? e.file_size(e1) : 0;
    auto mtime = e.last_write_time(e2).time_since_epoch().count();
    parts.push_back(
        absl::StrCat(e.path().filename().string(), ":", size, ":", mtime));
  }
  std::sort(parts.begin(), parts.end());
  return absl::StrJoin(parts, ";");
}

// The names and version policies of a models.pbtxt read from `path`.
absl::Status CheckModels(const v1::ModelRepositoryConfig& config,
                         const std::string& path) {
  std::set<std::string> seen;
  for (int i = 0; i < config.models_size(); ++i) {
    const auto& m = config.models(i);
    if (!IsValidModelName(m.name())) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": models[", i, "].name: '", m.name(),
          "' is not a model name (letters, digits, '_', '-', '.')"));
    }
    if (!seen.insert(m.name()).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": models[", i, "].name: '", m.name(), "' appears twice"));
    }
    if (!m.version_policy().empty() && m.version_policy() != "latest" &&
        m.version_policy() != "all") {
      return absl::InvalidArgumentError(absl::StrCat(
          path, ": models[", i, "].version_policy: '", m.version_policy(),
          "', expected \"latest\" or \"all\""));
    }
  }
  return absl::OkStatus();
}

bool AllFinite(const std::vector<float>& v) {
  return std::all_of(v.begin(), v.end(),
                     [](float x) { return std::isfinite(x); });
}

absl::Status CheckOutput(absl::string_view method, const std::vector<float>& v,
                         size_t expected) {
  if (v.size() != expected) {
    return absl::InvalidArgumentError(absl::StrCat(
        method, " answered ", v.size(), " values, expected ", expected));
  }
  if (!AllFinite(v)) {
    return absl::InvalidArgumentError(
        absl::StrCat(method, " answered non-finite values"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateBundle(const Bundle& bundle, absl::string_view model,
                            int64_t version) {
  const v1::ModelManifest& m = bundle.manifest();
  if (!m.name().empty() && m.name() != model) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest.name '", m.name(),
                     "' does not match the model '", model, "'"));
  }
  if (m.version() != 0 && m.version() != version) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest.version ", m.version(),
                     " does not match the folder ", version));
  }
  if (m.obs_dim() < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest.obs_dim: ", m.obs_dim()));
  }
  if (m.act_dim() < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest.act_dim: ", m.act_dim()));
  }
  if (m.embedding_dim() < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("manifest.embedding_dim: ", m.embedding_dim()));
  }
  if (m.level_names().empty()) {
    return absl::InvalidArgumentError("manifest.level_names: empty");
  }
  if (auto s = bundle.WarmUp(); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("WarmUp: ", s.message()));
  }

  // every method once, on synthetic inputs
  const int64_t steps = 4;
  std::vector<float> obs(steps * m.obs_dim(), 0.0f),
      act(steps * m.act_dim(), 0.0f), rewards(steps, 0.0f);
  TrajectoryInput traj{obs, act, steps, rewards};
  std::vector<float> mu, logvar;
  if (auto s = bundle.Embed({&traj, 1}, &mu, &logvar); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("Embed: ", s.message()));
  }
  const size_t dim = m.embedding_dim();
  if (auto s = CheckOutput("Embed (mean)", mu, dim); !s.ok()) return s;
  if (auto s = CheckOutput("Embed (log-variance)", logvar, dim); !s.ok())
    return s;

  std::vector<float> probs;
  if (auto s = bundle.Classify(mu, &probs); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("Classify: ", s.message()));
  }
  if (auto s = CheckOutput("Classify", probs, m.level_names_size()); !s.ok())
    return s;
  double sum = 0.0;
  for (float p : probs) sum += p;
  if (std::abs(sum - 1.0) > 1e-3) {
    return absl::InvalidArgumentError(
        absl::StrCat("Classify: probabilities sum to ", sum, ", not 1"));
  }

  std::vector<float> returns;
  if (auto s = bundle.PredictReturn(mu, &returns); !s.ok()) {
    return absl::Status(s.code(), absl::StrCat("PredictReturn: ", s.message()));
  }
  if (auto s = CheckOutput("PredictReturn", returns, 1); !s.ok()) return s;

  std::vector<float> state(m.obs_dim(), 0.0f), actions;
  absl::Status acted =
      bundle.Act(state, mu, /*deterministic=*/true, 0, &actions);
  if (acted.code() == absl::StatusCode::kFailedPrecondition)
    return absl::OkStatus();
  if (!acted.ok()) {
    return absl::Status(acted.code(), absl::StrCat("Act: ", acted.message()));
  }
  if (auto s = CheckOutput("Act", actions, m.act_dim()); !s.ok()) return s;
  // inside the manifest's action box (empty: [-1, 1]), up to float rounding
  // of the squashed output's affine map
  for (int i = 0; i < static_cast<int>(actions.size()); ++i) {
    const int d = i % m.act_dim();
    const double low = m.action_low_size() > d ? m.action_low(d) : -1.0;
    const double high = m.action_high_size() > d ? m.action_high(d) : 1.0;
    const double slack = 1e-5 * std::max(1.0, high - low);
    if (!(actions[i] >= low - slack && actions[i] <= high + slack)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "Act: action ", actions[i], " outside the manifest's action box [",
          low, ", ", high, "] in entry ", d));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<ModelRepository>> ModelRepository::Create(
    Options options) {
  if (!options.loader)
    return absl::InvalidArgumentError("ModelRepository: no loader");
  if (options.poll_interval < absl::ZeroDuration()) {
    return absl::InvalidArgumentError(
        "ModelRepository: negative poll interval");
  }
  auto repo = std::make_unique<ModelRepository>(Key(), std::move(options));
  {
    std::lock_guard<std::mutex> lock(repo->reload_mu_);
    auto changes = repo->ReloadLocked(/*initial=*/true);
    if (!changes.ok()) return changes.status();
  }
  repo->thread_ = std::thread([r = repo.get()] { r->ThreadMain(); });
  return repo;
}

ModelRepository::ModelRepository(Key, Options options)
    : options_(std::move(options)), snapshot_(std::make_shared<Snapshot>()) {}

ModelRepository::~ModelRepository() { Stop(); }

void ModelRepository::Stop() {
  std::deque<std::function<void(absl::StatusOr<std::vector<Change>>)>> orphans;
  {
    std::lock_guard<std::mutex> lock(thread_mu_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  thread_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  {
    std::lock_guard<std::mutex> lock(thread_mu_);
    orphans.swap(pending_);
  }
  for (auto& done : orphans)
    done(absl::UnavailableError("the model repository stopped"));
}

std::shared_ptr<const ModelRepository::Snapshot> ModelRepository::snapshot()
    const {
  std::lock_guard<std::mutex> lock(snapshot_mu_);
  return snapshot_;
}

absl::StatusOr<ServableRef> ModelRepository::Get(absl::string_view name,
                                                 int64_t version) const {
  std::shared_ptr<const Snapshot> snap = snapshot();
  auto it = snap->models.find(name);
  if (it == snap->models.end()) {
    std::vector<std::string> names;
    for (const auto& [n, e] : snap->models) names.push_back(n);
    return absl::NotFoundError(absl::StrCat(
        "model_spec.name: model '", name,
        "' is not served (serving: ", absl::StrJoin(names, ", "), ")"));
  }
  const ModelEntry& entry = it->second;
  if (version == 0) {
    if (entry.available.empty()) {
      return absl::NotFoundError(absl::StrCat("model_spec.name: model '", name,
                                              "' has no available version"));
    }
    return ServableRef{entry.available.rbegin()->second,
                       entry.available.rbegin()->first};
  }
  if (auto v = entry.available.find(version); v != entry.available.end())
    return ServableRef{v->second, version};
  if (auto r = entry.retiring.find(version); r != entry.retiring.end())
    return ServableRef{r->second.bundle, version};
  return absl::NotFoundError(absl::StrCat(
      "model_spec.version: model '", name, "' has no available version ",
      version, " (available: ", absl::StrJoin(AvailableVersions(name), ", "),
      ")"));
}

std::vector<int64_t> ModelRepository::AvailableVersions(
    absl::string_view name) const {
  std::shared_ptr<const Snapshot> snap = snapshot();
  std::vector<int64_t> out;
  auto it = snap->models.find(name);
  if (it == snap->models.end()) return out;
  for (const auto& [v, b] : it->second.available) out.push_back(v);
  for (const auto& [v, r] : it->second.retiring) out.push_back(v);
  std::sort(out.begin(), out.end());
  return out;
}

bool ModelRepository::HasModel(absl::string_view name) const {
  std::shared_ptr<const Snapshot> snap = snapshot();
  return snap->models.find(name) != snap->models.end();
}

std::vector<ModelRepository::ModelState> ModelRepository::List() const {
  std::shared_ptr<const Snapshot> snap = snapshot();
  std::vector<ModelState> out;
  for (const auto& [name, entry] : snap->models) {
    ModelState m;
    m.name = name;
    std::map<int64_t, VersionState> versions;
    for (const auto& [v, b] : entry.available) versions[v] = {v, true, ""};
    for (const auto& [v, r] : entry.retiring)
      versions[v] = {v, true, "", /*retiring=*/true, r.retire_at};
    for (const auto& [v, f] : entry.failed) versions[v] = {v, false, f.error};
    for (auto& [v, s] : versions) m.versions.push_back(std::move(s));
    if (!entry.available.empty()) {
      m.latest_version = entry.available.rbegin()->first;
      m.env_id = entry.available.rbegin()->second->manifest().env_id();
    }
    out.push_back(std::move(m));
  }
  return out;
}

absl::StatusOr<std::vector<ModelRepository::Change>> ModelRepository::Reload() {
  std::lock_guard<std::mutex> lock(reload_mu_);
  return ReloadLocked(/*initial=*/false);
}

void ModelRepository::ReloadAsync(
    std::function<void(absl::StatusOr<std::vector<Change>>)> done) {
  {
    std::lock_guard<std::mutex> lock(thread_mu_);
    if (!stopping_) {
      pending_.push_back(std::move(done));
      thread_cv_.notify_all();
      return;
    }
  }
  done(absl::UnavailableError("the model repository stopped"));
}

void ModelRepository::ThreadMain() {
  const Clock& clock = *options_.clock;
  const bool polling = options_.poll_interval > absl::ZeroDuration();
  absl::Time next_poll =
      polling ? clock.Now() + options_.poll_interval : absl::InfiniteFuture();
  while (true) {
    std::deque<std::function<void(absl::StatusOr<std::vector<Change>>)>>
        waiting;
    {
      std::unique_lock<std::mutex> lock(thread_mu_);
      // (Publish wakes this wait when a reload elsewhere retires a version)
      while (!stopping_ && pending_.empty()) {
        const absl::Time wake = std::min(next_poll, NextRetirement());
        if (clock.Now() >= wake) break;
        if (wake == absl::InfiniteFuture()) {
          thread_cv_.wait(lock);
        } else {
          clock.WaitUntil(thread_cv_, lock, wake);
        }
      }
      if (stopping_) return;
      waiting.swap(pending_);
    }
    if (!waiting.empty() || clock.Now() >= next_poll) {
      absl::StatusOr<std::vector<Change>> result = Reload();
      for (auto& done : waiting) done(result);
      if (polling) next_poll = clock.Now() + options_.poll_interval;
    } else {
      std::lock_guard<std::mutex> lock(reload_mu_);
      UnloadRetiredLocked();
    }
  }
}

absl::Time ModelRepository::NextRetirement() const {
  std::shared_ptr<const Snapshot> snap = snapshot();
  absl::Time next = absl::InfiniteFuture();
  for (const auto& [name, entry] : snap->models) {
    for (const auto& [v, r] : entry.retiring)
      next = std::min(next, r.retire_at);
  }
  return next;
}

void ModelRepository::Publish(std::shared_ptr<const Snapshot> next) {
  if (options_.metrics) {
    for (const auto& [name, entry] : next->models) {
      options_.metrics->SetLoadedVersions(
          name, entry.available.size() + entry.retiring.size());
    }
  }
  {
    std::lock_guard<std::mutex> lock(snapshot_mu_);
    snapshot_ = std::move(next);
  }
  // the repository thread may be waiting for an older retirement time
  { std::lock_guard<std::mutex> lock(thread_mu_); }
  thread_cv_.notify_all();
}

void ModelRepository::UnloadRetiredLocked() {
  std::shared_ptr<const Snapshot> prev = snapshot();
  const absl::Time now = options_.clock->Now();
  auto next = std::make_shared<Snapshot>(*prev);
  bool changed = false;
  for (auto& [name, entry] : next->models) {
    for (auto it = entry.retiring.begin(); it != entry.retiring.end();) {
      if (it->second.retire_at > now) {
        ++it;
        continue;
      }
      // (held by `prev`, by `next` and by the requests still using it)
      Log(LogLevel::kInfo, "model_version_unloaded",
          {{"model", name},
           {"version", it->first},
           {"reason", "retired"},
           {"in_use", it->second.bundle.use_count() - 2}});
      it = entry.retiring.erase(it);
      changed = true;
    }
  }
  if (changed) Publish(std::move(next));
}

void ModelRepository::RetireOrUnload(const ModelEntry& old, absl::Time now,
                                     ModelEntry* entry,
                                     std::vector<Change>* changes) const {
  const int64_t latest =
      entry->available.empty() ? 0 : entry->available.rbegin()->first;
  const bool retain = options_.retain_previous > absl::ZeroDuration();
  for (const auto& [version, bundle] : old.available) {
    if (entry->available.count(version)) continue;
    if (retain && version < latest) {
      const absl::Time at = now + options_.retain_previous;
      entry->retiring.emplace(version, RetiringVersion{bundle, at});
      changes->push_back({old.name, version, Change::Kind::kRetiring, ""});
      Log(LogLevel::kInfo, "model_version_retiring",
          {{"model", old.name},
           {"version", version},
           {"replaced_by", latest},
           {"retain_ms", absl::ToInt64Milliseconds(options_.retain_previous)}});
      continue;
    }
    changes->push_back({old.name, version, Change::Kind::kUnloaded, ""});
    Log(LogLevel::kInfo, "model_version_unloaded",
        {{"model", old.name},
         {"version", version},
         {"in_use", bundle.use_count() - 1}});
  }
  for (const auto& [version, retiring] : old.retiring) {
    if (entry->available.count(version)) continue;  // served again
    if (retiring.retire_at > now && version < latest) {
      entry->retiring.emplace(version, retiring);
      continue;
    }
    changes->push_back({old.name, version, Change::Kind::kUnloaded, ""});
    Log(LogLevel::kInfo, "model_version_unloaded",
        {{"model", old.name},
         {"version", version},
         {"reason", "retired"},
         {"in_use", retiring.bundle.use_count() - 1}});
  }
}

absl::StatusOr<std::shared_ptr<const Bundle>> ModelRepository::LoadAndValidate(
    const std::string& model, int64_t version, const std::string& dir) const {
  try {
    auto loaded = options_.loader(dir);
    if (!loaded.ok()) return loaded.status();
    if (*loaded == nullptr)
      return absl::InternalError("the loader returned no bundle");
    if (auto s = ValidateBundle(**loaded, model, version); !s.ok()) return s;
    // freed wherever its last user lets go; say so in the log
    return std::shared_ptr<const Bundle>(
        loaded->release(), [model, version](const Bundle* bundle) {
          std::unique_ptr<const Bundle> owned(bundle);
          owned.reset();
          Log(LogLevel::kInfo, "model_version_freed",
              {{"model", model}, {"version", version}});
        });
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("exception while loading: ", e.what()));
  }
}

absl::StatusOr<std::vector<ModelRepository::Change>>
ModelRepository::ReloadLocked(bool initial) {
  const std::string config_path =
      (fs::path(options_.root) / "models.pbtxt").string();
  auto config = ReadTextProto<v1::ModelRepositoryConfig>(config_path);
  absl::Status config_status = config.status();
  if (config_status.ok()) config_status = CheckModels(*config, config_path);
  if (!config_status.ok()) {
    if (initial) return config_status;
    Log(LogLevel::kError, "model_config_rejected",
        {{"path", config_path}, {"error", config_status.message()}});
    return absl::FailedPreconditionError(
        absl::StrCat(config_status.message(),
                     " (the previous configuration keeps serving)"));
  }

  std::shared_ptr<const Snapshot> prev = snapshot();
  auto next = std::make_shared<Snapshot>();
  std::vector<Change> changes;
  const absl::Time now = options_.clock->Now();

  for (const auto& m : config->models()) {
    if (options_.metrics) options_.metrics->AddModel(m.name());
    ModelEntry entry;
    entry.name = m.name();
    fs::path base =
        m.base_path().empty() ? fs::path(m.name()) : fs::path(m.base_path());
    if (base.is_relative()) base = fs::path(options_.root) / base;
    entry.base_path = base.lexically_normal().string();
    entry.serve_all = m.version_policy() == "all";
    const ModelEntry* old = nullptr;
    if (auto it = prev->models.find(m.name()); it != prev->models.end())
      old = &it->second;

    std::vector<VersionFolder> folders;
    std::string list_error;
    if (auto listed = ListVersionFolders(entry.base_path); listed.ok()) {
      folders = *std::move(listed);
    } else {
      list_error = std::string(listed.status().message());
    }
    entry.folder_error = list_error;
    if (!list_error.empty() &&
        (old == nullptr || old->folder_error != list_error)) {
      Log(LogLevel::kWarning, "model_folder_unreadable",
          {{"model", m.name()}, {"error", list_error}});
    }
    if (!entry.serve_all) std::reverse(folders.begin(), folders.end());
    for (const auto& [version, dir] : folders) {
      if (old != nullptr) {
        if (auto it = old->available.find(version);
            it != old->available.end()) {
          entry.available.emplace(version, it->second);
          if (!entry.serve_all) break;
          continue;
        }
        // served again (a rollback): the retiring bundle, not a new load
        if (auto it = old->retiring.find(version); it != old->retiring.end()) {
          entry.available.emplace(version, it->second.bundle);
          changes.push_back({m.name(), version, Change::Kind::kLoaded, ""});
          Log(LogLevel::kInfo, "model_version_restored",
              {{"model", m.name()}, {"version", version}});
          if (!entry.serve_all) break;
          continue;
        }
      }
      std::string fingerprint = Fingerprint(dir);
      if (old != nullptr) {
        if (auto it = old->failed.find(version);
            it != old->failed.end() && it->second.fingerprint == fingerprint) {
          entry.failed.emplace(version, it->second);
          continue;
        }
      }
      absl::Time start = absl::Now();
      auto bundle = LoadAndValidate(m.name(), version, dir);
      if (bundle.ok()) {
        entry.available.emplace(version, *std::move(bundle));
        changes.push_back({m.name(), version, Change::Kind::kLoaded, ""});
        if (options_.metrics) options_.metrics->CountLoad(m.name());
        Log(LogLevel::kInfo, "model_version_loaded",
            {{"model", m.name()},
             {"version", version},
             {"path", dir},
             {"ms", absl::ToInt64Milliseconds(absl::Now() - start)}});
        if (!entry.serve_all) break;
      } else {
        std::string error(bundle.status().message());
        entry.failed.emplace(version, FailedVersion{fingerprint, error});
        changes.push_back({m.name(), version, Change::Kind::kFailed, error});
        if (options_.metrics) options_.metrics->CountLoadFailure(m.name());
        Log(LogLevel::kError, "model_version_refused",
            {{"model", m.name()},
             {"version", version},
             {"path", dir},
             {"code", StatusCodeName(bundle.status().code())},
             {"error", error}});
      }
    }
    // failures of folders that are gone are forgotten; of folders below the
    // served latest version are kept for ListModels
    if (old != nullptr) {
      RetireOrUnload(*old, now, &entry, &changes);
      for (const auto& [version, failed] : old->failed) {
        if (entry.failed.count(version) || entry.available.count(version))
          continue;
        bool still_there = std::any_of(
            folders.begin(), folders.end(),
            [v = version](const auto& f) { return f.version == v; });
        if (still_there) entry.failed.emplace(version, failed);
      }
    }
    if (entry.available.empty() &&
        (initial || (old && !old->available.empty()))) {
      Log(LogLevel::kWarning, "model_unavailable",
          {{"model", m.name()}, {"path", entry.base_path}});
    }
    next->models.emplace(m.name(), std::move(entry));
  }
  for (const auto& [name, old] : prev->models) {
    if (next->models.find(name) != next->models.end()) continue;
    std::vector<int64_t> versions;
    for (const auto& [version, bundle] : old.available)
      versions.push_back(version);
    for (const auto& [version, retiring] : old.retiring)
      versions.push_back(version);
    for (int64_t version : versions) {
      changes.push_back({name, version, Change::Kind::kUnloaded, ""});
      Log(LogLevel::kInfo, "model_version_unloaded",
          {{"model", name},
           {"version", version},
           {"reason", "removed from models.pbtxt"}});
    }
    if (options_.metrics) options_.metrics->SetLoadedVersions(name, 0);
  }
  Publish(std::move(next));
  return changes;
}

}  // namespace vte::serving
