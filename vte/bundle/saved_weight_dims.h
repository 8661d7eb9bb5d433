// Checks of a bundle's saved weight files against the dimensions its
// manifest declares, read before the modules are built, so that a
// disagreement is reported as the manifest field that is wrong rather than
// as a shape mismatch deep inside libtorch.
//
// Thread safety: free functions without shared state.
#ifndef VTE_BUNDLE_SAVED_WEIGHT_DIMS_H_
#define VTE_BUNDLE_SAVED_WEIGHT_DIMS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"

namespace vte {

// The manifest's file name, as every bundle loading error names it.
inline constexpr char kManifestFile[] = "manifest.pbtxt";

// Checks that size(dim) - offset of the tensor at the dotted checkpoint key
// `key` ("decoder.net.0.weight", parameter or buffer) of the module saved at
// `path` equals `expected`. InvalidArgument naming `field` if it differs,
// naming `key` if the file has no such tensor (or it has too few
// dimensions) or does not read.
absl::Status CheckSavedDim(const std::string& path, const std::string& key,
                           int64_t dim, int64_t expected, int64_t offset,
                           const std::string& field);

}  // namespace vte

#endif  // VTE_BUNDLE_SAVED_WEIGHT_DIMS_H_
