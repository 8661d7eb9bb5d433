#include "vte/util/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

absl::Status ErrnoError(absl::string_view what, const std::string& path) {
  return absl::UnavailableError(
      absl::StrCat(what, " ", path, ": ", std::strerror(errno)));
}

absl::Status FsyncPath(const std::string& path, bool directory) {
  const int fd =
      ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return ErrnoError("cannot open", path);
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return ErrnoError("cannot fsync", path);
  return absl::OkStatus();
}

std::string ParentOf(const std::string& path) {
  std::filesystem::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

}  // namespace

absl::StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read ", path));
  return ss.str();
}

std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<int> counter{0};
  return absl::StrCat(path, ".tmp.", ::getpid(), ".", counter.fetch_add(1));
}

absl::Status CommitTemporaryFile(const std::string& temporary_path,
                                 const std::string& final_path) {
  if (auto s = FsyncPath(temporary_path, false); !s.ok()) return s;
  if (std::rename(temporary_path.c_str(), final_path.c_str()) != 0) {
    return ErrnoError(absl::StrCat("cannot rename ", temporary_path, " to"),
                      final_path);
  }
  return FsyncPath(ParentOf(final_path), true);
}

absl::Status WriteFileAtomically(const std::string& path,
                                 absl::string_view contents) {
  const std::string tmp = TemporaryPathFor(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return ErrnoError("cannot create", tmp);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      return ErrnoError("cannot write", tmp);
    }
  }
  auto s = CommitTemporaryFile(tmp, path);
  if (!s.ok()) std::remove(tmp.c_str());
  return s;
}

absl::Status MakeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("cannot create folder ", path, ": ", ec.message()));
  }
  return absl::OkStatus();
}

uint64_t Fnv1a64(absl::string_view bytes, uint64_t state) {
  uint64_t h = state;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

absl::StatusOr<uint64_t> FileFnv1a64(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("cannot open ", path, ": ", std::strerror(errno)));
  }
  std::vector<char> chunk(1 << 20);
  uint64_t h = kFnv1a64Offset;
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    h = Fnv1a64(
        absl::string_view(chunk.data(), static_cast<size_t>(in.gcount())), h);
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat("cannot read ", path));
  return h;
}

absl::Status VerifyFileDigest(const std::string& path, int64_t size,
                              uint64_t fnv1a64) {
  if (size >= 0) {
    std::error_code ec;
    const auto actual = std::filesystem::file_size(path, ec);
    if (ec) {
      return absl::NotFoundError(
          absl::StrCat("cannot open ", path, ": ", ec.message()));
    }
    if (static_cast<int64_t>(actual) != size) {
      return absl::DataLossError(absl::StrCat(
          path, ": size ", actual, " differs from the expected ", size));
    }
  }
  VTE_ASSIGN_OR_RETURN(const uint64_t digest, FileFnv1a64(path));
  if (digest != fnv1a64) {
    return absl::DataLossError(
        absl::StrCat(path, ": digest differs from the expected one"));
  }
  return absl::OkStatus();
}

bool FileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace vte
