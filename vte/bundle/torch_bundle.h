// Loading a version folder into the libtorch servable behind the torch-free
// vte::Bundle interface (vte/serving/servable.h). The server plugs LoadBundle
// into its model repository; the trainer, the exporters and the benchmarks
// call it directly.
//
// Thread safety: LoadBundle may run concurrently with itself and with calls
// on already loaded bundles; the returned bundle is owned by the caller.
#ifndef VTE_BUNDLE_TORCH_BUNDLE_H_
#define VTE_BUNDLE_TORCH_BUNDLE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "vte/serving/servable.h"

namespace vte {

// Loads models/<name>/<version>/: parses manifest.pbtxt, checks every weight
// file against its digest and the manifest's dimensions against the weights.
// Errors name the file and the field that is wrong.
absl::StatusOr<std::unique_ptr<Bundle>> LoadBundle(
    const std::string& version_dir);

namespace internal {
// LoadBundle with the version checked against `folder_name` instead of the
// folder's own name (the exporter checks <version>.tmp before renaming it).
absl::StatusOr<std::unique_ptr<Bundle>> LoadBundleAs(
    const std::string& version_dir, const std::string& folder_name);
}  // namespace internal

}  // namespace vte

#endif  // VTE_BUNDLE_TORCH_BUNDLE_H_
