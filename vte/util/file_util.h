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

// FNV-1a 64-bit digest, to detect torn or corrupted files.
uint64_t Fnv1a64(absl::string_view bytes);

}  // namespace vte

#endif  // VTE_UTIL_FILE_UTIL_H_
