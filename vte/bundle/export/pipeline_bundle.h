// The bundle `vte-trainer pipeline` exports, from its finished stage
// folders: the encoder run (vte, vte_mlp, gcpc or gcpc_nr: model.pbtxt and
// its weights), the heads run (heads.pbtxt, classifier.pt, regressor.pt)
// and, for VTE and skill pooling, the LOVE run (love.pt).
#ifndef VTE_BUNDLE_EXPORT_PIPELINE_BUNDLE_H_
#define VTE_BUNDLE_EXPORT_PIPELINE_BUNDLE_H_

#include <string>

#include "absl/status/statusor.h"
#include "vte/bundle/export/bundle_export.h"

namespace vte {

// The manifest and weight files for ExportBundle: the encoder run's
// model.pbtxt (dims, preprocessing, statistics, configs, dataset and seeds)
// with the heads run's heads config, return statistics and metrics. With
// `skill_pooling` the encoder is the mean of the LOVE skill logits (no VAE,
// no Act policy). Errors: a run's manifest cannot be read.
absl::StatusOr<BundleParts> PipelineBundleParts(const std::string& encoder_dir,
                                                const std::string& heads_dir,
                                                const std::string& love_dir,
                                                bool skill_pooling);

// The newest version folder of models_root/name that already holds these
// weights (every role of `parts` with the same digest; files a version got
// later, such as a search index or a cloned policy, do not count), or ""
// if none does or a weight file cannot be read.
std::string FindExportedVersion(const BundleParts& parts,
                                const std::string& models_root,
                                const std::string& name);

}  // namespace vte

#endif  // VTE_BUNDLE_EXPORT_PIPELINE_BUNDLE_H_
