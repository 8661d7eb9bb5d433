// Writes a model bundle (models/<name>/<version>/: weight files plus
// manifest.pbtxt with their digests and the provenance) that Bundle::Load
// and the server's model repository read. Torch-free: the modules are saved
// by their own Save* functions first and handed over as files.
//
// Atomic: everything goes to <version>.tmp first, which is checked by
// loading it as a Bundle and then renamed to <version>, so a polling server
// sees a version whole or not at all.
#ifndef VTE_BUNDLE_EXPORT_BUNDLE_EXPORT_H_
#define VTE_BUNDLE_EXPORT_BUNDLE_EXPORT_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "vte/serving/servable.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct BundleParts {
  // Everything but name, version, files and the provenance fields filled in
  // below (env_id, dims, level_names, encoder, embedding_dim, preprocessing,
  // statistics, configs, act_policy, ...).
  vte::v1::ModelManifest manifest;
  // Saved modules by role ("love", "vte", "classifier", "regressor",
  // "policy"): each is copied to <role>.pt in the version folder.
  std::map<std::string, std::string> weight_files;
  // Provenance: the dataset is digested (FNV-1a 64) when the path is set.
  std::string dataset_path;
  std::string command_line;
  std::map<std::string, uint64_t> seeds;
  std::map<std::string, double> stage_seconds;
  // Test-split metrics ("accuracy", "regression_rel_error", ...).
  std::map<std::string, double> metrics;
};

// Exports `parts` as models_root/name/<version> and returns the version:
// `version_or_0` if positive (AlreadyExists if that folder exists), else one
// more than the largest numeric version there (1 for a new model). The
// manifest gets name, version, files (size + digest), provenance git commit
// (GitCommit()) and creation time (UtcNowIso8601()). Fails without
// publishing anything if the bundle does not load (LoadBundle's error).
absl::StatusOr<int64_t> ExportBundle(const BundleParts& parts,
                                     const std::string& models_root,
                                     const std::string& name,
                                     int64_t version_or_0);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_BUNDLE_EXPORT_H_
