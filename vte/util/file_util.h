// Whole-file I/O with crash-safe writes.
#ifndef VTE_UTIL_FILE_UTIL_H_
#define VTE_UTIL_FILE_UTIL_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace vte {

absl::StatusOr<std::string> ReadFile(const std::string& path);

// Writes `contents` to a temporary file in the same folder, fsyncs it, renames
// it over `path` and fsyncs the folder: readers see the old file or the new
// one, never a torn one, even after kill -9 or a power cut.
absl::Status WriteFileAtomically(const std::string& path,
                                 absl::string_view contents);

// Makes the temporary name WriteFileAtomically-style writers use next to
// `path` (unique per process and call).
std::string TemporaryPathFor(const std::string& path);

// fsyncs `path` (a file) and its parent folder, then renames it to `final_path`
// and fsyncs the folder again. For writers that produce the temporary file
// themselves (HDF5, torch::save).
absl::Status CommitTemporaryFile(const std::string& temporary_path,
                                 const std::string& final_path);

// Creates `path` and its parents if missing.
absl::Status MakeDirectories(const std::string& path);

bool FileExists(const std::string& path);

// FNV-1a 64-bit digest, to detect torn or corrupted files. `state` chains
// calls: Fnv1a64(b, Fnv1a64(a)) == Fnv1a64(a + b).
inline constexpr uint64_t kFnv1a64Offset = 0xcbf29ce484222325ULL;
uint64_t Fnv1a64(absl::string_view bytes, uint64_t state = kFnv1a64Offset);

// Fnv1a64 of a file's bytes, read in chunks (a dataset is ~130 MB; its
// digest needs no copy of it in memory).
absl::StatusOr<uint64_t> FileFnv1a64(const std::string& path);

// Checks that the file at `path` has `size` bytes (skipped when size < 0) and
// the FNV-1a digest `fnv1a64`: NotFound when it cannot be opened, DataLoss
// naming the path and what differs otherwise.
absl::Status VerifyFileDigest(const std::string& path, int64_t size,
                              uint64_t fnv1a64);

}  // namespace vte

#endif  // VTE_UTIL_FILE_UTIL_H_
