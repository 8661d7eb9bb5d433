// The provenance a training stage stamps into its model manifest: the
// dataset (path and digest; the digest left unset if the file cannot be
// read), the build's git commit, the time and the command line.
#ifndef VTE_MODELS_TRAINING_PROVENANCE_H_
#define VTE_MODELS_TRAINING_PROVENANCE_H_

#include <string>

#include "vte/v1/model_manifest.pb.h"

namespace vte {

void StampTrainingProvenance(const std::string& dataset_path,
                             const std::string& command_line,
                             vte::v1::ProvenanceInfo* prov);

}  // namespace vte

#endif  // VTE_MODELS_TRAINING_PROVENANCE_H_
