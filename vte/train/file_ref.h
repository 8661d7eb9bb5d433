// The manifest entry of a bundle file: its path in the bundle folder, its
// size and FNV-1a digest, which the loader checks before it trusts a file.
#ifndef VTE_TRAIN_FILE_REF_H_
#define VTE_TRAIN_FILE_REF_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

// The entry for `path` (relative to the manifest's folder) holding `bytes`.
vte::v1::FileRef FileRefFor(absl::string_view path, absl::string_view bytes);

// Reads `dir`/`name` and makes its entry (path `name`).
absl::StatusOr<vte::v1::FileRef> ReadFileRef(const std::string& dir,
                                             const std::string& name);

}  // namespace vte

#endif  // VTE_TRAIN_FILE_REF_H_
