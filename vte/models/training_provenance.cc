#include "vte/models/training_provenance.h"

#include "vte/util/build_info.h"
#include "vte/util/file_util.h"

namespace vte {

void StampTrainingProvenance(const std::string& dataset_path,
                             const std::string& command_line,
                             vte::v1::ProvenanceInfo* prov) {
  prov->set_dataset_path(dataset_path);
  if (!dataset_path.empty()) {
    if (auto digest = FileFnv1a64(dataset_path); digest.ok())
      prov->set_dataset_fnv1a64(*digest);
  }
  prov->set_git_commit(GitCommit());
  prov->set_created(UtcNowIso8601());
  prov->set_command_line(command_line);
}

}  // namespace vte
