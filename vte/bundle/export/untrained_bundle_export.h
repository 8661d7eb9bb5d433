// Freshly initialised (untrained) model bundles that vte-server loads like
// trained ones: a pipeline config's architecture at its real sizes, for
// measuring the server's footprint, or a tiny VTE-MLP that exports in a
// second, for the deploy and fuzz tests and the demo before trained bundles
// are shipped. The manifest has the levels low / medium / expert, identity
// observation and embedding statistics, return statistics 1000 +- 500 and
// the VTE decoder as its Act policy.
#ifndef VTE_BUNDLE_EXPORT_UNTRAINED_BUNDLE_EXPORT_H_
#define VTE_BUNDLE_EXPORT_UNTRAINED_BUNDLE_EXPORT_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "vte/v1/pipeline_config.pb.h"

namespace vte {

// The smallest sensible VTE-MLP pipeline for `env_id` (not checked here):
// one 16-wide transformer block, a 4-dimensional embedding, one 16-wide
// hidden layer in each head.
vte::v1::PipelineConfig TinyUntrainedPipeline(const std::string& env_id);

struct UntrainedBundleOptions {
  std::string models_root;  // the bundle goes to <models_root>/<name>/
  std::string name;
  int64_t version = 0;       // 0: one more than the newest (ExportBundle)
  uint64_t seed = 1;         // torch seed of the initial weights
  std::string command_line;  // provenance
};

// Exports `pipeline`'s encoder (LOVE + VTE when its vte.input is
// SKILL_LOGITS, else VTE-MLP) and heads with initial weights; returns the
// version written. Stages the weight files in
// <models_root>/.untrained_<name> (removed afterwards). Sets the global torch
// seed. Errors: an unknown environment, an invalid VTE config, or
// ExportBundle's.
absl::StatusOr<int64_t> ExportUntrainedBundle(
    const vte::v1::PipelineConfig& pipeline,
    const UntrainedBundleOptions& options);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_UNTRAINED_BUNDLE_EXPORT_H_
