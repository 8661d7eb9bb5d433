#include "vte/bundle/saved_weight_dims.h"

#include <torch/torch.h>

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

// A tensor of a saved module by its dotted checkpoint key; an undefined
// tensor if the file has no such key.
absl::StatusOr<torch::Tensor> ReadSavedTensor(const std::string& path,
                                              const std::string& key) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    std::vector<std::string> parts = absl::StrSplit(key, '.');
    torch::serialize::InputArchive* current = &archive;
    std::vector<torch::serialize::InputArchive> nested(parts.size());
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      if (!current->try_read(parts[i], nested[i])) return torch::Tensor();
      current = &nested[i];
    }
    torch::Tensor t;
    if (!current->try_read(parts.back(), t) &&
        !current->try_read(parts.back(), t, /*is_buffer=*/true)) {
      return torch::Tensor();
    }
    return t;
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot read ", path, ": ", e.what_without_backtrace()));
  }
}

}  // namespace

absl::Status CheckSavedDim(const std::string& path, const std::string& key,
                           int64_t dim, int64_t expected, int64_t offset,
                           const std::string& field) {
  VTE_ASSIGN_OR_RETURN(torch::Tensor t, ReadSavedTensor(path, key));
  if (!t.defined() || t.dim() <= dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": no parameter ", key, " of the expected architecture"));
  }
  const int64_t got = t.size(dim) - offset;
  if (got != expected) {
    return absl::InvalidArgumentError(absl::StrCat(
        kManifestFile, ": ", field, " is ", expected, " but the weights in ",
        path, " have ", got, " (", key, ")"));
  }
  return absl::OkStatus();
}

}  // namespace vte
