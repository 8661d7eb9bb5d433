// ExportBundle: copy the weights into <version>.tmp, write the manifest with
// digests and provenance, load it back as a Bundle, rename to <version>.
#include "vte/bundle/export/bundle_export.h"

#include <filesystem>
#include <string>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/train/file_ref.h"
#include "vte/util/build_info.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/status_macros.h"
#include "vte/util/version_folders.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

}  // namespace

absl::StatusOr<int64_t> ExportBundle(const BundleParts& parts,
                                     const std::string& models_root,
                                     const std::string& name,
                                     int64_t version_or_0) {
  if (name.empty() || name.find('/') != std::string::npos || name[0] == '.')
    return absl::InvalidArgumentError(
        absl::StrCat("bad model name \"", name, "\""));
  const std::string base = models_root + "/" + name;
  VTE_RETURN_IF_ERROR(MakeDirectories(base));
  VTE_ASSIGN_OR_RETURN(const std::vector<VersionFolder> existing,
                       ListVersionFolders(base));
  const int64_t version = version_or_0 > 0   ? version_or_0
                          : existing.empty() ? 1
                                             : existing.back().version + 1;
  const std::string final_dir = absl::StrCat(base, "/", version);
  if (FileExists(final_dir)) {
    return absl::AlreadyExistsError(
        absl::StrCat(final_dir, " exists; versions are immutable"));
  }
  const std::string tmp_dir = final_dir + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp_dir, ec);  // a torn earlier attempt
  VTE_RETURN_IF_ERROR(MakeDirectories(tmp_dir));
  auto fail = [&](absl::Status s) {
    fs::remove_all(tmp_dir, ec);
    return s;
  };

  vte::v1::ModelManifest m = parts.manifest;
  m.set_name(name);
  m.set_version(version);
  m.clear_files();
  for (const auto& [role, source] : parts.weight_files) {
    auto bytes = ReadFile(source);
    if (!bytes.ok()) {
      return fail(absl::Status(
          bytes.status().code(),
          absl::StrCat("weights for ", role, ": ", bytes.status().message())));
    }
    // <role> + the source's extension (".pt" for torch archives, ".bin"
    // for a search index carried over from an older version)
    const std::string ext = std::filesystem::path(source).extension().string();
    const std::string file = role + (ext.empty() ? ".pt" : ext);
    if (absl::Status s = WriteFileAtomically(tmp_dir + "/" + file, *bytes);
        !s.ok())
      return fail(s);
    (*m.mutable_files())[role] = FileRefFor(file, *bytes);
  }
  for (const auto& [k, v] : parts.metrics) (*m.mutable_metrics())[k] = v;
  auto* prov = m.mutable_provenance();
  if (!parts.dataset_path.empty()) {
    prov->set_dataset_path(parts.dataset_path);
    auto digest = FileFnv1a64(parts.dataset_path);
    if (!digest.ok()) {
      return fail(
          absl::Status(digest.status().code(),
                       absl::StrCat("dataset: ", digest.status().message())));
    }
    prov->set_dataset_fnv1a64(*digest);
  }
  prov->set_git_commit(GitCommit());
  prov->set_created(UtcNowIso8601());
  if (!parts.command_line.empty()) prov->set_command_line(parts.command_line);
  for (const auto& [k, v] : parts.seeds) (*prov->mutable_seeds())[k] = v;
  for (const auto& [k, v] : parts.stage_seconds)
    (*prov->mutable_stage_seconds())[k] = v;
  if (absl::Status s = WriteTextProto(tmp_dir + "/manifest.pbtxt", m); !s.ok())
    return fail(s);

  // refuse to publish what the server could not load
  auto loaded = internal::LoadBundleAs(tmp_dir, absl::StrCat(version));
  if (!loaded.ok()) return fail(loaded.status());
  if (absl::Status s = (*loaded)->WarmUp(); !s.ok()) return fail(s);
  loaded->reset();

  if (absl::Status s = CommitTemporaryFile(tmp_dir, final_dir); !s.ok())
    return fail(s);
  return version;
}

}  // namespace vte
