// Puts a trained conditional IQ-Learn policy into a bundle: a new version of
// the bundle's model = the old version's weights and manifest + the actor as
// files["policy"], with act_policy CONDITIONAL_IQ and the conditioning it
// expects, so the server's Act uses it. Refused unless the bundle feeds the
// policy what it was trained on: the same environment and dims, the same
// observation statistics, and (embedding conditioning) the same encoder
// weights and embedding statistics.
#ifndef VTE_BUNDLE_EXPORT_IQ_POLICY_EXPORT_H_
#define VTE_BUNDLE_EXPORT_IQ_POLICY_EXPORT_H_

#include <cstdint>
#include <map>
#include <string>

#include "absl/status/statusor.h"

namespace vte {

struct IqPolicyExportOptions {
  std::string bundle_dir;    // models/<name>/<version>: the starting point
  std::string run_dir;       // the IQ-Learn run folder (run.pbtxt, config)
  std::string actor_path;    // default: run_dir/policy.pt
  std::string models_root;   // the new version goes to models_root/<name>/
  std::string name;          // default: the bundle's name
  std::string command_line;  // provenance
  std::map<std::string, double> metrics;  // added to the manifest's
};

// Returns the new version number.
absl::StatusOr<int64_t> ExportIqPolicy(const IqPolicyExportOptions& options);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_IQ_POLICY_EXPORT_H_
