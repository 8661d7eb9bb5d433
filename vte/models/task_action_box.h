// The action box a model is trained and served in: the registered task's
// (vte/env/action_box.h), recorded in the model manifest so that a bundle
// carries it (a bundle of an unregistered task has none: [-1, 1]).
//
// Pure functions; thread-safe.
#ifndef VTE_MODELS_TASK_ACTION_BOX_H_
#define VTE_MODELS_TASK_ACTION_BOX_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "vte/v1/model_manifest.pb.h"

namespace vte {

struct ActionBox {
  std::vector<double> low, high;  // both empty: [-1, 1]
};

// The box of a registered task (an id or alias) with `act_dim` actions;
// empty for any other id, or when the task's act_dim differs (a synthetic
// dataset labelled with a task's id).
ActionBox TaskActionBox(absl::string_view env_id, int act_dim);

// The manifest's action_low / action_high.
ActionBox ManifestActionBox(const vte::v1::ModelManifest& m);
void SetManifestActionBox(const ActionBox& box, vte::v1::ModelManifest* m);

// InvalidArgument naming the field when the manifest's box is not act_dim
// entries of low < high (or empty).
absl::Status CheckManifestActionBox(const vte::v1::ModelManifest& m);

}  // namespace vte

#endif  // VTE_MODELS_TASK_ACTION_BOX_H_
