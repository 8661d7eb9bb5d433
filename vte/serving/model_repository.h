// The model repository: which versions of which models are serving, and the
// machinery that changes that without disturbing requests.
//
// On disk (TF Serving / Triton layout):
//   <root>/models.pbtxt          a vte.v1.ModelRepositoryConfig
//   <base_path>/<version>/...    one folder per version, named by a positive
//                                integer (default base_path: <root>/<name>;
//                                a relative base_path is relative to <root>)
// Folders whose names are not all digits (e.g. "3.tmp" while a version is
// being written) are ignored, so writing a version under a temporary name
// and renaming it makes it appear atomically.
//
// Version policy per model: "latest" (the default) serves the highest
// version that loads; "all" serves every version that loads.
//
// Life of a version: it is loaded through the BundleLoader, validated (the
// manifest agrees with the model name and folder, dims are positive, and
// every method answers synthetic inputs with outputs of the right size and
// finite values) and warmed up, all on the repository's own thread, then
// swapped in atomically. A version that fails any step is refused: logged
// with its reason, counted (vte_model_load_failures_total), reported by
// ListModels, and not retried until its folder changes; whatever served
// before keeps serving. Requests hold a shared_ptr<const Bundle>, so a
// request finishes on the version it started with, and a version that is
// no longer served is freed after its last request lets go.
//
// Retirement: a version that stops being served while a newer one of its
// model serves (replaced by a reload, or its folder removed) stays loaded
// for `retain_previous` and keeps answering Get calls that name it, listed
// as retiring, so that clients pinned to it can move to the new version
// without a failed call. It then unloads on the repository thread (or at
// the next reload), and is freed once its last request lets go. A version
// the serving one falls back to (a rollback) is served again at once,
// without loading; a model removed from models.pbtxt unloads at once.
//
// A bad models.pbtxt fails Create; at a later poll it is logged and the
// previous configuration is kept.
//
// Thread-safe: Get and List may be called from any thread at any time;
// reloads are serialised on the repository thread (or the caller of Reload).
// Time (retirement, the poll interval) is read from `clock`.
#ifndef VTE_SERVING_MODEL_REPOSITORY_H_
#define VTE_SERVING_MODEL_REPOSITORY_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "vte/serving/clock.h"
#include "vte/serving/metrics.h"
#include "vte/serving/servable.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/model_repository_config.pb.h"

namespace vte::serving {

// Turns a version folder into a Bundle (vte::LoadBundle in production).
using BundleLoader = std::function<absl::StatusOr<std::unique_ptr<Bundle>>(
    const std::string& version_dir)>;

// One version of one model, lent to a request.
struct ServableRef {
  std::shared_ptr<const Bundle> bundle;
  int64_t version = 0;
};

class ModelRepository {
 public:
  struct Options {
    std::string root;  // the folder holding models.pbtxt
    // Re-read interval; zero = only on Reload / ReloadAsync.
    absl::Duration poll_interval = absl::Seconds(1);
    BundleLoader loader;
    ServingMetrics* metrics = nullptr;  // optional; must outlive the repository
    // How long a replaced version keeps answering calls that name it; zero
    // unloads it at once.
    absl::Duration retain_previous = absl::ZeroDuration();
    const Clock* clock = Clock::Real();  // must outlive the repository
  };

  // What a reload changed.
  struct Change {
    enum class Kind { kLoaded, kUnloaded, kFailed, kRetiring };
    std::string model;
    int64_t version = 0;
    Kind kind = Kind::kLoaded;
    std::string error;  // kFailed: why
  };

  struct VersionState {
    int64_t version = 0;
    bool available = false;  // false: refused, see `error`
    std::string error;
    // Available, but replaced: answers calls naming it until `retire_at`.
    bool retiring = false;
    absl::Time retire_at = absl::InfiniteFuture();
  };
  struct ModelState {
    std::string name;
    std::string env_id;                  // of the latest available version
    int64_t latest_version = 0;          // 0 = none available
    std::vector<VersionState> versions;  // ascending
  };

  // Reads models.pbtxt and loads every model's versions before returning
  // (broken versions are refused as above; a model may end up with no
  // version). Starts the repository thread. InvalidArgument / NotFound for a
  // missing or malformed models.pbtxt or an empty loader.
  static absl::StatusOr<std::unique_ptr<ModelRepository>> Create(
      Options options);

  // Stops the repository thread; bundles still held by requests stay alive
  // until released.
  ~ModelRepository();

  ModelRepository(const ModelRepository&) = delete;
  ModelRepository& operator=(const ModelRepository&) = delete;

  // The bundle that answers `name` at `version` (0 = latest; a retiring
  // version answers only when named). NotFound names the model or version
  // and lists what is available. The pointer keeps the version loaded: hold
  // it for the duration of one request, not longer.
  absl::StatusOr<ServableRef> Get(absl::string_view name,
                                  int64_t version) const;

  // Every version of `name` that answers calls naming it (served and
  // retiring), ascending (empty if unknown).
  std::vector<int64_t> AvailableVersions(absl::string_view name) const;

  // Whether `name` is in the current models.pbtxt.
  bool HasModel(absl::string_view name) const;

  // Snapshot of every configured model, by name.
  std::vector<ModelState> List() const;

  // Re-reads models.pbtxt and the version folders now, on the calling
  // thread, and returns what changed. FailedPrecondition if models.pbtxt
  // became unreadable (the previous configuration keeps serving).
  absl::StatusOr<std::vector<Change>> Reload();

  // The same on the repository thread; `done` runs there. After the
  // repository stopped, `done` gets Unavailable at once.
  void ReloadAsync(
      std::function<void(absl::StatusOr<std::vector<Change>>)> done);

  // Stops the repository thread (pending ReloadAsync calls get Unavailable).
  // Idempotent; Get keeps working.
  void Stop();

 private:
  struct Key {
    explicit Key() = default;
  };

 public:
  // Use Create.
  ModelRepository(Key, Options options);

 private:
  struct FailedVersion {
    std::string fingerprint;  // of the folder when it failed
    std::string error;
  };
  struct RetiringVersion {
    std::shared_ptr<const Bundle> bundle;
    absl::Time retire_at;
  };
  struct ModelEntry {
    std::string name;
    std::string base_path;
    bool serve_all = false;
    std::map<int64_t, std::shared_ptr<const Bundle>> available;
    std::map<int64_t, RetiringVersion> retiring;  // none of them available
    std::map<int64_t, FailedVersion> failed;
    // why the version folders could not be listed at the last poll; a poll
    // logs it only when it changes, not every poll interval
    std::string folder_error;
  };
  // What readers see: replaced whole by a reload, never mutated.
  struct Snapshot {
    std::map<std::string, ModelEntry, std::less<>> models;
  };

  absl::StatusOr<std::vector<Change>> ReloadLocked(bool initial);
  // Decides the fate of the versions `old` served or retired that `entry`
  // (its next state) no longer serves: retiring, or unloaded.
  void RetireOrUnload(const ModelEntry& old, absl::Time now, ModelEntry* entry,
                      std::vector<Change>* changes) const;
  // Unloads the retiring versions whose time is up (reload_mu_ held).
  void UnloadRetiredLocked();
  // The earliest retire_at in the snapshot (InfiniteFuture if none).
  absl::Time NextRetirement() const;
  void Publish(std::shared_ptr<const Snapshot> next);
  absl::StatusOr<std::shared_ptr<const Bundle>> LoadAndValidate(
      const std::string& model, int64_t version, const std::string& dir) const;
  std::shared_ptr<const Snapshot> snapshot() const;
  void ThreadMain();

  const Options options_;

  mutable std::mutex snapshot_mu_;
  std::shared_ptr<const Snapshot> snapshot_;  // guarded by snapshot_mu_

  std::mutex reload_mu_;  // serialises reloads

  std::mutex thread_mu_;
  std::condition_variable thread_cv_;
  bool stopping_ = false;
  std::deque<std::function<void(absl::StatusOr<std::vector<Change>>)>> pending_;
  std::thread thread_;
};

// Checks a freshly loaded bundle: manifest fields, and one call of every
// method on synthetic inputs (a short zero trajectory, its embedding, a zero
// state) with outputs of the declared sizes, finite, probabilities summing to 1
// and actions in [-1, 1]. Act may answer FailedPrecondition (no policy). Runs
// WarmUp first.
absl::Status ValidateBundle(const Bundle& bundle, absl::string_view model,
                            int64_t version);

}  // namespace vte::serving

#endif  // VTE_SERVING_MODEL_REPOSITORY_H_
