// Owning handles for MuJoCo's C structs and model loading from the MJCF files
// compiled into the binary (so programs never depend on the working folder).
#ifndef VTE_ENV_MUJOCO_MODEL_H_
#define VTE_ENV_MUJOCO_MODEL_H_

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace vte {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// A compiled model is immutable once loaded and shared by every Env that
// simulates it; each Env owns its own mjData.
using SharedMjModel = std::shared_ptr<const mjModel>;

// The MJCF text of a shipped model ("hopper.xml", ...), or NotFound.
absl::StatusOr<absl::string_view> EmbeddedModelXml(absl::string_view name);

// Compiles MJCF text. `name` is only used in error messages and as the
// virtual file name. MuJoCo's error buffer becomes InvalidArgument.
absl::StatusOr<MjModelPtr> LoadModelFromXml(absl::string_view name,
                                            absl::string_view xml);

// Compiles an MJCF file from disk (used by the conformance test).
absl::StatusOr<MjModelPtr> LoadModelFromFile(const std::string& path);

// Loads a shipped model once per process and returns the shared instance.
absl::StatusOr<SharedMjModel> SharedEmbeddedModel(absl::string_view name);

}  // namespace vte

#endif  // VTE_ENV_MUJOCO_MODEL_H_
