#include "vte/util/version_folders.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace vte {

absl::StatusOr<std::vector<VersionFolder>> ListVersionFolders(
    const std::string& base) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::directory_iterator it(base, ec);
  if (ec) return absl::NotFoundError(absl::StrCat(base, ": ", ec.message()));
  std::vector<VersionFolder> out;
  for (const fs::directory_entry& e : it) {
    const std::string name = e.path().filename().string();
    // 18 digits keep every accepted name inside int64_t.
    if (name.empty() || name.size() > 18 ||
        !std::all_of(name.begin(), name.end(), [](char c) {
          return absl::ascii_isdigit(static_cast<unsigned char>(c));
        })) {
      continue;
    }
    std::error_code dir_ec;
    int64_t v = 0;
    if (!e.is_directory(dir_ec) || !absl::SimpleAtoi(name, &v) || v < 1) {
      continue;
    }
    out.push_back({v, e.path().string()});
  }
  std::sort(out.begin(), out.end(),
            [](const VersionFolder& a, const VersionFolder& b) {
              return a.version < b.version;
            });
  return out;
}

namespace {

// The parent of `p`, "." instead of the empty path.
std::string ParentOrDot(const std::filesystem::path& p) {
  const std::filesystem::path parent = p.parent_path();
  return parent.empty() ? "." : parent.string();
}

}  // namespace

std::string ModelBaseOfVersion(const std::string& version_dir) {
  std::filesystem::path p =
      std::filesystem::path(version_dir).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return ParentOrDot(p);
}

std::string RepositoryOfVersion(const std::string& version_dir) {
  return ParentOrDot(ModelBaseOfVersion(version_dir));
}

}  // namespace vte
