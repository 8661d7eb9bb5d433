// The numbered version folders of a model base path (models/<name>/<N>), the
// layout TF Serving uses and every tool here reads.
#ifndef VTE_UTIL_VERSION_FOLDERS_H_
#define VTE_UTIL_VERSION_FOLDERS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct VersionFolder {
  int64_t version = 0;
  std::string path;  // base + "/" + the folder's name
};

// The sub-folders of `base` named by a version number (1 to 18 decimal
// digits, value at least 1), in ascending order of version. Other entries
// (files, "tmp", "3.partial", "0") are ignored. NotFound when `base` cannot be
// listed.
absl::StatusOr<std::vector<VersionFolder>> ListVersionFolders(
    const std::string& base);

// The base path <root>/<name> of the version folder `version_dir`
// (<root>/<name>/<N>, a trailing separator allowed); "." for a bare "<N>".
std::string ModelBaseOfVersion(const std::string& version_dir);

// The repository root <root> holding the version folder `version_dir`:
// where the next version of the same model is published. "." for a path
// without two parents.
std::string RepositoryOfVersion(const std::string& version_dir);

}  // namespace vte

#endif  // VTE_UTIL_VERSION_FOLDERS_H_
