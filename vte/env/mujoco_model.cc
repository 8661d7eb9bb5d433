#include "vte/env/mujoco_model.h"

#include <cstring>
#include <map>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "vte/env/embedded_assets.h"

namespace vte {
namespace {

// Owns a virtual file system and the file buffers MuJoCo allocates in it.
class ScopedVfs {
 public:
  ScopedVfs() : vfs_(std::make_unique<mjVFS>()) { mj_defaultVFS(vfs_.get()); }
  ~ScopedVfs() { mj_deleteVFS(vfs_.get()); }
  ScopedVfs(const ScopedVfs&) = delete;
  ScopedVfs& operator=(const ScopedVfs&) = delete;
  mjVFS* get() { return vfs_.get(); }

 private:
  std::unique_ptr<mjVFS> vfs_;  // ~2 MB: keep it off the stack
};

}  // namespace

absl::StatusOr<absl::string_view> EmbeddedModelXml(absl::string_view name) {
  for (const EmbeddedAsset& asset : EmbeddedAssets()) {
    if (asset.name == name) return asset.contents;
  }
  return absl::NotFoundError(
      absl::StrCat("no shipped model named '", name, "'"));
}

absl::StatusOr<MjModelPtr> LoadModelFromXml(absl::string_view name,
                                            absl::string_view xml) {
  ScopedVfs vfs;
  const std::string file(name);
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(),
                          static_cast<int>(xml.size())) != 0) {
    return absl::InternalError(
        absl::StrCat("cannot create virtual file ", file));
  }
  const int index = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs.get()->filedata[index], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* model = mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error));
  if (model == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot compile model ", file, ": ", error));
  }
  return MjModelPtr(model);
}

absl::StatusOr<MjModelPtr> LoadModelFromFile(const std::string& path) {
  char error[1024] = {0};
  mjModel* model = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (model == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot compile model ", path, ": ", error));
  }
  return MjModelPtr(model);
}

absl::StatusOr<SharedMjModel> SharedEmbeddedModel(absl::string_view name) {
  static std::mutex mu;
  static std::map<std::string, SharedMjModel, std::less<>> cache;
  std::lock_guard<std::mutex> lock(mu);
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  auto xml = EmbeddedModelXml(name);
  if (!xml.ok()) return xml.status();
  auto model = LoadModelFromXml(name, *xml);
  if (!model.ok()) return model.status();
  SharedMjModel shared(model->release(), MjModelDeleter());
  cache.emplace(std::string(name), shared);
  return shared;
}

}  // namespace vte
