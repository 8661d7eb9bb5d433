#include "vte/train/file_ref.h"

#include <cstdint>

#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {

vte::v1::FileRef FileRefFor(absl::string_view path, absl::string_view bytes) {
  vte::v1::FileRef ref;
  ref.set_path(std::string(path));
  ref.set_size(static_cast<int64_t>(bytes.size()));
  ref.set_fnv1a64(Fnv1a64(bytes));
  return ref;
}

absl::StatusOr<vte::v1::FileRef> ReadFileRef(const std::string& dir,
                                             const std::string& name) {
  VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(dir + "/" + name));
  return FileRefFor(name, bytes);
}

}  // namespace vte
